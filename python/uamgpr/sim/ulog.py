"""PX4 ULog files of a flight (issue 21), for Flight Review, PlotJuggler and pyulog.

The file follows the ULog specification (version 1; docs.px4.io, "ULog File Format"): a
16-byte header (the magic ``ULog\\x01\\x12\\x35``, the version byte, the start time in
µs), a flag-bits message first, then the definitions (information messages and one format
message per topic), then the data section: one "add logged message" per topic and one data
message per topic and control step, in time order. Every message is a 3-byte header
(``uint16`` payload size, ``uint8`` type) and its payload, little-endian, fields packed in
the order the format gives.

Topics, with PX4's names and field names where PX4 has the topic (µs timestamps from the
start of the flight; angles in rad, rates in rad/s, NED frames):

* ``vehicle_attitude`` (``q``: the attitude the flight computer measured, Hamilton
  w, x, y, z, body to NED) and ``vehicle_attitude_groundtruth`` (the true one), as PX4's
  simulation logs them;
* ``vehicle_attitude_setpoint`` (``q_d``: the attitude command);
* ``vehicle_angular_velocity`` (``xyz``: measured) and ``vehicle_angular_velocity_groundtruth``;
* ``vehicle_rates_setpoint`` (``roll``, ``pitch``, ``yaw``: the outer loop's rate command);
* ``actuator_motors`` (``control``: 12 slots as PX4's, the 8 rotors' throttle commands in
  the first 8, NaN in the unused 4, as PX4 marks them);
* ``vehicle_local_position`` (``x``, ``y``, ``z``, ``vx``, ``vy``, ``vz``: NED);
* our own: ``uamgpr_disturbance_estimate`` (``estimate`` and ``variance`` on p, q, r),
  ``uamgpr_disturbance`` (``lumped``: the true lumped disturbance the estimate is for),
  ``uamgpr_moment_setpoint`` (``xyz``, N·m) and ``uamgpr_wind`` (``velocity``, NED m/s).

Values are stored as ``float`` (IEEE single): what ULog's plot tools read; the histories
of the ``.npz`` keep the double precision.
"""

from __future__ import annotations

import os
import struct
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_write
from ..errors import ParameterError

if TYPE_CHECKING:
    from .flight import SimulationResult

__all__ = ["MAGIC", "TOPICS", "ULOG_VERSION", "euler_to_quaternion", "save_ulog", "ulog_bytes"]

#: The first 7 bytes of every ULog file.
MAGIC = b"ULog\x01\x12\x35"
#: The file format version written.
ULOG_VERSION = 1

_TYPES = {"uint64_t": "<u8", "uint16_t": "<u2", "float": "<f4"}

#: Topic → its fields (ULog type, name, array length or 0 for a scalar).
TOPICS: dict[str, tuple[tuple[str, str, int], ...]] = {
    "vehicle_attitude": (("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0), ("float", "q", 4)),
    "vehicle_attitude_groundtruth": (("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                                     ("float", "q", 4)),
    "vehicle_attitude_setpoint": (("uint64_t", "timestamp", 0), ("float", "q_d", 4)),
    "vehicle_angular_velocity": (("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                                 ("float", "xyz", 3)),
    "vehicle_angular_velocity_groundtruth": (("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                                             ("float", "xyz", 3)),
    "vehicle_rates_setpoint": (("uint64_t", "timestamp", 0), ("float", "roll", 0), ("float", "pitch", 0),
                               ("float", "yaw", 0)),
    "actuator_motors": (("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                        ("uint16_t", "reversible_flags", 0), ("float", "control", 12)),
    "vehicle_local_position": (("uint64_t", "timestamp", 0), ("float", "x", 0), ("float", "y", 0), ("float", "z", 0),
                               ("float", "vx", 0), ("float", "vy", 0), ("float", "vz", 0)),
    "uamgpr_disturbance_estimate": (("uint64_t", "timestamp", 0), ("float", "estimate", 3), ("float", "variance", 3)),
    "uamgpr_disturbance": (("uint64_t", "timestamp", 0), ("float", "lumped", 3)),
    "uamgpr_moment_setpoint": (("uint64_t", "timestamp", 0), ("float", "xyz", 3)),
    "uamgpr_wind": (("uint64_t", "timestamp", 0), ("float", "velocity", 3)),
}  # fmt: skip


def euler_to_quaternion(euler: Any) -> np.ndarray:
    """Hamilton quaternions (w, x, y, z), body to NED, of ZYX Euler angles (n, 3) rad
    (roll φ, pitch θ, yaw ψ): q = q_z(ψ) q_y(θ) q_x(φ)."""
    e = np.asarray(euler, dtype=np.float64)
    c, s = np.cos(e / 2), np.sin(e / 2)
    (cr, cp, cy), (sr, sp, sy) = c.T, s.T
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)  # fmt: skip


def _body_to_ned(euler: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v (n, 3) in body axes, in NED: R = R_z(ψ) R_y(θ) R_x(φ) applied row by row."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(euler).T, np.sin(euler).T
    r = np.empty((len(euler), 3, 3))
    r[:, 0] = np.stack([cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy], axis=-1)
    r[:, 1] = np.stack([cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy], axis=-1)
    r[:, 2] = np.stack([-sp, sr * cp, cr * cp], axis=-1)
    out: np.ndarray = np.einsum("nij,nj->ni", r, v)
    return out


def _message(kind: str, payload: bytes) -> bytes:
    if len(payload) > 0xFFFF:
        raise ParameterError("ulog", f"a {kind!r} message of {len(payload)} bytes does not fit ULog's 16-bit size")
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _info(key: str, value: str) -> bytes:
    data = value.encode()
    k = f"char[{len(data)}] {key}".encode()
    return _message("I", bytes([len(k)]) + k + data)


def _format(topic: str) -> bytes:
    fields = "".join(f"{t}[{n}] {name};" if n else f"{t} {name};" for t, name, n in TOPICS[topic])
    return _message("F", f"{topic}:{fields}".encode())


def _dtype(topic: str) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = [("size", "<u2"), ("type", "u1"), ("msg_id", "<u2")]
    for t, name, n in TOPICS[topic]:
        out.append((f"{topic}.{name}", (_TYPES[t], (n,)) if n else _TYPES[t]))
    return out


def _values(result: SimulationResult, us: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Each topic's fields but ``timestamp`` (``us``, the samples' times in µs)."""
    nan = np.full((len(us), 4), np.nan)
    return {
        "vehicle_attitude": {"timestamp_sample": us, "q": euler_to_quaternion(result.measured_euler)},
        "vehicle_attitude_groundtruth": {"timestamp_sample": us, "q": euler_to_quaternion(result.euler)},
        "vehicle_attitude_setpoint": {"q_d": euler_to_quaternion(result.command)},
        "vehicle_angular_velocity": {"timestamp_sample": us, "xyz": result.measured_rates},
        "vehicle_angular_velocity_groundtruth": {"timestamp_sample": us, "xyz": result.rates},
        "vehicle_rates_setpoint": {"roll": result.rate_command[:, 0], "pitch": result.rate_command[:, 1],
                                   "yaw": result.rate_command[:, 2]},  # fmt: skip
        "actuator_motors": {"timestamp_sample": us, "reversible_flags": np.zeros(len(us), np.uint16),
                            "control": np.hstack([result.throttle, nan])},  # fmt: skip
        "vehicle_local_position": {
            **{k: result.position[:, i] for i, k in enumerate(("x", "y", "z"))},
            **{k: v for k, v in zip(("vx", "vy", "vz"), _body_to_ned(np.asarray(result.euler), np.asarray(result.velocity)).T)},
        },
        "uamgpr_disturbance_estimate": {"estimate": result.estimate, "variance": result.estimate_variance},
        "uamgpr_disturbance": {"lumped": result.disturbance},
        "uamgpr_moment_setpoint": {"xyz": result.moment_command},
        "uamgpr_wind": {"velocity": result.wind},
    }  # fmt: skip


def ulog_bytes(result: SimulationResult) -> bytes:
    """The ULog file of ``result`` (module docs). A flight with no samples is refused."""
    n = len(result.t)
    if n == 0:
        raise ParameterError("result", "has no samples: a ULog file needs at least one")
    try:
        package = version("uamgpr")
    except PackageNotFoundError:  # pragma: no cover - a source tree without metadata
        package = "unknown"
    out = [MAGIC, bytes([ULOG_VERSION]), struct.pack("<Q", 0)]
    # Flag bits: no compatible or incompatible flag, no appended data.
    out.append(_message("B", bytes(16) + struct.pack("<3Q", 0, 0, 0)))
    for key, value in (("sys_name", "uamgpr"), ("ver_sw", package), ("uamgpr_scenario", result.scenario.name),
                       ("uamgpr_estimator", result.estimator)):  # fmt: skip
        out.append(_info(key, value))
    topics = list(TOPICS)
    out += [_format(t) for t in topics]
    out += [_message("A", struct.pack("<BH", 0, i) + t.encode()) for i, t in enumerate(topics)]
    # One record per control step: every topic's data message, in time order.
    dtype = np.dtype([(f"{t}#{name}", kind) for t in topics for name, kind in _dtype(t)])
    rows = np.zeros(n, dtype=dtype)
    us = np.round(np.asarray(result.t) * 1e6).astype(np.uint64)
    values = _values(result, us)
    for i, t in enumerate(topics):
        size = sum(np.dtype(kind).itemsize for _, kind in _dtype(t)) - 3
        rows[f"{t}#size"] = size
        rows[f"{t}#type"] = ord("D")
        rows[f"{t}#msg_id"] = i
        rows[f"{t}#{t}.timestamp"] = us
        for name, v in values[t].items():
            rows[f"{t}#{t}.{name}"] = v
    out.append(rows.tobytes())
    return b"".join(out)


def save_ulog(result: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Write :func:`ulog_bytes` of ``result`` to ``path`` atomically."""
    data = ulog_bytes(result)

    def write(f: IO[bytes]) -> None:
        f.write(data)

    return atomic_write(path, write)
