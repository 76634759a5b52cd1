"""The model file of a :class:`~uamgpr.learn.gp.GaussianProcess`: its byte format, how a
file is opened and checked before it is parsed, and the training context it records.

    :meth:`GaussianProcess.save <uamgpr.learn.gp.GaussianProcess.save>` writes, atomically, format version 3: one header line of
    JSON, ``{"bytes": N, "format": "uamgpr.GaussianProcess", "sha256": …, "version": 3}``,
    then exactly N payload bytes (the payload's JSON with sorted keys and no spaces, and
    a final newline); the hash is over those N stored bytes. The payload holds the
    settings, the training data, the hyperparameters, the normalisation, the factor and α,
    and what a flight computer needs besides: ``context`` (:class:`TrainingContext`: the
    feature names, one per input, and the vehicle parameters and autopilot gains the
    training data were flown with; ``fit(X, y, context=...)`` records it) and
    ``data_sha256``, the SHA-256 of the model as the flight computer holds it, over
    little-endian numbers, not over the JSON's text: the layout of
    ``uam_core::integrity`` (and :mod:`uamgpr.firmware.export`; computed by :func:`uamgpr.learn.integrity.data_hash`) for this one model in float64 and
    its feature codes. Firmware recomputes it from exported data
    (``uam_core::integrity::compensator_digest``). :meth:`GaussianProcess.load`

    * opens only regular files (a directory, FIFO, device or socket is rejected at once,
      without blocking);
    * rejects a file larger than ``max_bytes`` (default :data:`DEFAULT_MAX_FILE_BYTES`,
      64 MiB) from its size, before reading;
    * reads the header (at most 4 KiB) and checks the format, version and announced
      size, then reads the payload and checks its hash *before* parsing it (a file that
      is not a model file is rejected after reading its first 4 KiB);
    * validates every setting exactly as the constructor does, every shape and number,
      refits the posterior from the stored data and hyperparameters and compares it with
      the stored factor and α, and recomputes ``data_sha256`` from the refitted model.

    Any problem is a :class:`uamgpr.errors.ModelFileError` that names the key. Files of
    versions 1 and 2 (earlier releases) record no feature names, vehicle or gains: ``load``
    refuses them with a :class:`ModelFileError` that says so and how to re-save them,
    :meth:`GaussianProcess.upgrade_file` (``uamgpr upgrade-model OLD --out NEW --features
    …``), which reads them with the same checks and writes version 3 atomically.

This module reads and writes bytes and checks the file's frame (header, size, hash) and
the context; :meth:`GaussianProcess._from_payload <uamgpr.learn.gp.GaussianProcess>`
validates the payload's model (it refits the posterior).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from dataclasses import dataclass
from typing import Any

from .. import _core
from ..errors import ModelFileError, ParameterError
from ..sim.metrics import AXES
from ..sim.vehicle import VEHICLE_FIELDS, gains_json, vehicle_json
from ..validation import describe, integer, real
from .features import FEATURES, feature_code

__all__ = [
    "DEFAULT_MAX_FILE_BYTES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "TrainingContext",
    "canonical",
    "check_context",
    "check_keys",
    "encode",
    "read_model_file",
]

#: Name written in every model file.
FORMAT_NAME = "uamgpr.GaussianProcess"
#: Version of the model-file format this module writes and loads (1 and 2 are read only by
#: :meth:`GaussianProcess.upgrade_file`).
FORMAT_VERSION = 3
#: Default size limit of a model file read by :meth:`GaussianProcess.load` (bytes).
DEFAULT_MAX_FILE_BYTES = 64 * 2**20
#: Longest header line of a version-2 model file (bytes, with its newline).
_HEADER_MAX = 4096


@dataclass(frozen=True)
class TrainingContext:
    """What a model was trained for, recorded in its file (format version 3) and exported
    with it: ``features``, the input names, one per column of X (of
    :data:`uamgpr.learn.features.FEATURES`, no repeats); ``vehicle`` and ``gains``, the controller's
    vehicle model and autopilot gains the training data were flown with
    (``uamgpr.data.paper_dataset`` gives them as ``dataset.roll.context``); ``axis``, the
    rate axis whose disturbance the model estimates (``"roll"``, ``"pitch"``, ``"yaw"``:
    p, q, r), or None for a model of no particular axis; export refuses a model given in
    another axis's slot."""

    features: tuple[str, ...]
    vehicle: _core.VehicleParams
    gains: _core.AutopilotGains
    axis: str | None = None

    def __post_init__(self) -> None:
        names = self.features
        if isinstance(names, str) or not isinstance(names, (tuple, list)) or not names:
            raise ParameterError("features", f"must be a non-empty sequence of feature names, got {describe(names)}")
        for k, f in enumerate(names):
            if not isinstance(f, str) or f not in FEATURES:
                raise ParameterError(f"features[{k}]", f"must be one of {', '.join(FEATURES)}, got {describe(f)}")
        if len(set(names)) != len(names):
            raise ParameterError("features", f"must not repeat a name, got {list(names)}")
        object.__setattr__(self, "features", tuple(names))
        if not isinstance(self.vehicle, _core.VehicleParams):
            raise ParameterError("vehicle", f"must be a uamgpr.VehicleParams, got {describe(self.vehicle)}")
        if not isinstance(self.gains, _core.AutopilotGains):
            raise ParameterError("gains", f"must be a uamgpr.AutopilotGains, got {describe(self.gains)}")
        if self.axis is not None and self.axis not in AXES:
            raise ParameterError("axis", f"must be one of {', '.join(AXES)} or None, got {describe(self.axis)}")

    @property
    def feature_codes(self) -> list[int]:
        """The features' codes (index in ``uam_core::estimator::Feature::ALL``)."""
        return [feature_code(f) for f in self.features]

    def to_json(self) -> dict[str, Any]:
        """The context as plain JSON data (the ``context`` of a model file)."""
        return {
            "features": list(self.features),
            "vehicle": vehicle_json(self.vehicle),
            "gains": gains_json(self.gains),
            "axis": self.axis,
        }

    @classmethod
    def from_json(cls, data: object) -> TrainingContext:
        """The context of :meth:`to_json`'s data; a bad key raises :class:`ModelFileError`
        naming it (``context.vehicle.mass``)."""
        if not isinstance(data, dict):
            raise ModelFileError(f"context must be a JSON object, got {describe(data)}")
        check_keys("context", data, {"features", "vehicle", "gains", "axis"})
        vehicle, gains = data["vehicle"], data["gains"]
        for key, value, fields in (("vehicle", vehicle, set(VEHICLE_FIELDS)), ("gains", gains, {"tau_outer", "tau_inner"})):
            if not isinstance(value, dict):
                raise ModelFileError(f"context.{key} must be a JSON object, got {describe(value)}")
            check_keys(f"context.{key}", value, fields)
        numbers: dict[str, dict[str, Any]] = {"vehicle": {}, "gains": {}}
        for part, values in (("vehicle", vehicle), ("gains", gains)):
            for k, x in values.items():
                try:
                    numbers[part][k] = _checked_number(f"context.{part}.{k}", x)
                except ParameterError as e:
                    raise ModelFileError(str(e)) from None
        try:
            v = _core.VehicleParams(**numbers["vehicle"])
        except ParameterError as e:
            raise ModelFileError(f"context.vehicle.{e}") from None
        try:
            g = _core.AutopilotGains(**numbers["gains"])
        except ParameterError as e:
            raise ModelFileError(f"context.gains.{e}") from None
        features = data["features"]
        if not isinstance(features, list):
            raise ModelFileError(f"context.features must be a list of names, got {describe(features)}")
        try:
            return cls(tuple(features), v, g, data["axis"])
        except ParameterError as e:
            raise ModelFileError(f"context.{e}") from None


def _checked_number(name: str, value: object) -> Any:
    """A real number or a list of them, as JSON holds them (bool refused)."""
    if isinstance(value, list):
        return [real(f"{name}[{k}]", x) for k, x in enumerate(value)]
    return real(name, value)



def check_context(context: object, d: int) -> None:
    """``context`` is None or a :class:`TrainingContext` with one feature per input."""
    if context is None:
        return
    if not isinstance(context, TrainingContext):
        raise ParameterError("context", f"must be a TrainingContext, got {describe(context)}")
    if len(context.features) != d:
        raise ParameterError(
            "features", f"names {len(context.features)} inputs ({', '.join(context.features)}) but X has {d} columns"
        )


def read_model_file(name: str, max_bytes: object) -> tuple[int, Any]:
    """The format version and the payload of model file ``name`` (header, size and hash
    checked as the module docs say)."""
    limit = integer("max_bytes", max_bytes, 1, 2**62)
    head, rest = _open_model_file(name, limit)
    try:
        return _payload_of(head, rest, limit)
    except ModelFileError as e:
        raise ModelFileError(f"{name}: {e}") from None



def canonical(payload: dict[str, Any]) -> bytes:
    """The payload's JSON as stored: sorted keys, no spaces, no NaN."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def encode(payload: dict[str, Any]) -> bytes:
    """A version-3 model file of ``payload``: the header line, then the payload's bytes."""
    body = canonical(payload) + b"\n"
    header = {
        "bytes": len(body),
        "format": FORMAT_NAME,
        "sha256": hashlib.sha256(body).hexdigest(),
        "version": FORMAT_VERSION,
    }
    return json.dumps(header, sort_keys=True).encode() + b"\n" + body


def check_keys(where: str, d: dict[Any, Any], expected: set[str]) -> None:
    missing = sorted(expected - set(d))
    if missing:
        raise ModelFileError(f"{where} has no {', '.join(missing)}")
    extra = sorted(map(str, set(d) - expected))
    if extra:
        raise ModelFileError(f"{where} has unexpected keys: {', '.join(extra)}")


_FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _open_model_file(name: str, limit: int) -> tuple[bytes, bytes]:
    """The first bytes (at most :data:`_HEADER_MAX`) of the regular file ``name`` and the
    rest (at most ``limit`` bytes in all). Opened without blocking (a FIFO), checked to be
    a regular file and not larger than ``limit`` from its size before anything is read."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(name, flags)
    except OSError as e:
        raise ModelFileError(f"{name}: cannot read the model file: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = next((k for test, k in _FILE_KINDS if test(st.st_mode)), "not a regular file")
            raise ModelFileError(f"{name}: is {kind}, not a regular file; a model file is written by GaussianProcess.save")
        if st.st_size > limit:
            raise ModelFileError(
                f"{name}: the file has {st.st_size} bytes, more than the limit of {limit} "
                "(pass a larger max_bytes to GaussianProcess.load if the file is a model you trust)"
            )
        with os.fdopen(os.dup(fd), "rb") as f:
            head = f.read(min(_HEADER_MAX, limit))
            rest = b""
            if len(head) == min(_HEADER_MAX, limit) and _looks_like_model(head):
                rest = f.read(limit - len(head) + 1)
    except OSError as e:
        raise ModelFileError(f"{name}: cannot read the model file: {e.strerror or e}") from None
    finally:
        os.close(fd)
    if len(head) + len(rest) > limit:
        raise ModelFileError(f"{name}: the file grew beyond the limit of {limit} bytes while it was read")
    return head, rest


def _looks_like_model(head: bytes) -> bool:
    """Whether the first bytes can start a model file (JSON object): garbage is rejected
    after reading its first :data:`_HEADER_MAX` bytes only."""
    return head.lstrip(b" \t\r\n").startswith(b"{")


class _NonFinite(Exception):
    """A NaN or ±Infinity constant met while parsing (located afterwards)."""


def _reject_constant(constant: str) -> float:
    raise _NonFinite(constant)


def _non_finite_path(node: Any, path: str = "") -> str | None:
    """Where the first NaN or ±inf of a parsed JSON value is: ``alpha[0]``, ``context.vehicle.mass``."""
    if isinstance(node, float) and not math.isfinite(node):
        return path or "the document"
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        found = _non_finite_path(value, f"{path}[{key}]" if isinstance(key, int) else f"{path}.{key}" if path else key)
        if found is not None:
            return found
    return None


def _parse_json(data: bytes, what: str) -> Any:
    try:
        text = data.decode("utf-8")
        return json.loads(text, parse_constant=_reject_constant)
    except _NonFinite as e:
        try:
            where = _non_finite_path(json.loads(text))
        except (ValueError, RecursionError):  # broken after the constant too
            where = None
        at = f"'s {where} is" if where else " contains"
        raise ModelFileError(f"the model file{at} {e}, which is not a valid number") from None
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        if isinstance(e, ModelFileError):
            raise
        raise ModelFileError(f"not a complete uamgpr model file ({what}; truncated or edited?): {e}") from None


def _payload_of(head: bytes, rest: bytes, limit: int) -> tuple[int, Any]:
    """The version and payload of a model file whose first bytes are ``head`` and the
    others ``rest``: version 3 or 2 (header line, then its announced bytes, hash checked
    before parsing) or version 1 (one JSON document, parsed, then its hash checked)."""
    if not _looks_like_model(head):
        raise ModelFileError(f"not a {FORMAT_NAME} file (it does not start with a JSON header)")
    newline = head.find(b"\n")
    header: Any = None
    if newline >= 0:
        try:
            header = json.loads(head[:newline].decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            header = None
    if isinstance(header, dict) and "payload" not in header and "version" in header:
        return _payload_v2(header, head[newline + 1 :] + rest, limit)
    doc = _parse_json(head + rest, "JSON document")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise ModelFileError(f"not a {FORMAT_NAME} file")
    version = doc.get("version")
    if type(version) is not int or version != 1:
        raise ModelFileError(
            f"model file version {version!r} is not supported (this uamgpr reads versions 1, 2 and 3)"
        )
    payload = doc.get("payload")
    if not isinstance(payload, dict):
        raise ModelFileError("the model file has no payload")
    try:
        stored = canonical(payload)
    except (TypeError, ValueError) as e:
        raise ModelFileError(f"invalid model contents: {e}") from None
    if hashlib.sha256(stored).hexdigest() != doc.get("sha256"):
        raise ModelFileError("checksum mismatch: the model file was edited or corrupted")
    return 1, payload


def _payload_v2(header: dict[str, Any], body: bytes, limit: int) -> tuple[int, Any]:
    if header.get("format") != FORMAT_NAME:
        raise ModelFileError(f"not a {FORMAT_NAME} file")
    version = header.get("version")
    if type(version) is not int or version not in (2, 3):
        raise ModelFileError(f"model file version {version!r} is not supported (this uamgpr reads versions 1, 2 and 3)")
    check_keys("the header", header, {"bytes", "format", "sha256", "version"})
    size, digest = header["bytes"], header["sha256"]
    if not isinstance(size, int) or isinstance(size, bool) or not 0 < size <= limit:
        raise ModelFileError(f"the header's bytes must be an integer in 1 … {limit}, got {describe(size)}")
    if not isinstance(digest, str) or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise ModelFileError(f"the header's sha256 must be 64 lower-case hex digits, got {describe(digest)}")
    if len(body) != size:
        raise ModelFileError(
            f"the header announces {size} payload bytes but the file has {len(body)} after it "
            f"({'truncated' if len(body) < size else 'appended to'}?)"
        )
    if hashlib.sha256(body).hexdigest() != digest:
        raise ModelFileError("checksum mismatch: the model file was edited or corrupted")
    return version, _parse_json(body, "payload")
