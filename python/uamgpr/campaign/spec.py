"""A campaign specification's parts: the dispersions (a path into the scenario
document, a distribution, its parameters), how they are drawn, and how a specification
file's keys are checked, each :class:`~uamgpr.errors.ParameterError` naming the key and
its line (:class:`Where`). The campaign itself is :class:`uamgpr.campaign.Campaign`.

Paths: ``"gusts[0].amplitude[1]"`` names a scalar of the scenario's TOML document
(:meth:`uamgpr.Scenario.to_toml`) or of a Scenario object (:func:`read_path`).
Distributions (:data:`DISTRIBUTIONS`): ``uniform`` (low, high), ``normal`` (mean, std),
``truncnormal`` (mean, std, low, high), ``choice`` (values, optional weights) or
``seed`` (a whole number in 0 … 2⁶³ − 1, :data:`uamgpr.validation.NOISE_SEED_MAX`, for
the noise seeds of turbulence and sensors).
"""

from __future__ import annotations

import hashlib
import math
import re
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..learn.gp import GaussianProcess
from ..sim import scenarios
from ..sim.scenario import Scenario, line_of
from ..validation import NOISE_SEED_MAX, SEED_MAX, toml_number, whole

__all__ = [
    "DISTRIBUTIONS",
    "EXAMPLE_SPEC",
    "SPEC_KEYS",
    "Dispersion",
    "ModelSource",
    "Where",
    "base_scenario",
    "dispersion",
    "file_sha256",
    "model_source",
    "parse_path",
    "read_path",
    "set_path",
    "support",
    "whole_number",
]

#: Distributions a dispersion may draw from, with their parameters.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "seed": (),
}
SPEC_KEYS = ("name", "description", "runs", "seed", "scenario", "controllers", "models", "dispersions", "report")
_PATH_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]|(\.)")


EXAMPLE_SPEC = """\
# A Monte Carlo campaign (uamgpr campaign run THIS.toml --out DIR).
# Case 1 of the paper (step (10, 10, 0) deg against d = (50, 50, 0) deg/s²), with the
# plant's inertia, the disturbance and the step dispersed; three controllers compared
# on the same dispersed runs.
name = "case1-dispersed"
description = "Case 1 with inertia, disturbance and command dispersed"
runs = 200                       # uamgpr campaign run --runs N overrides this
seed = 2026                      # master seed: run k is the same with any number of workers
scenario = "case1"               # a named scenario (uamgpr scenarios) or a scenario file, FILE.toml
controllers = ["baseline", "observer", "gpr"]

[models]                         # the GP models of gpr: trained once for the campaign ...
seed = 0                         # ... on the base scenario's disturbance, with this seed
# files = ["roll.json", "pitch.json", "yaw.json"]   # or flown from model files instead

[report]
metric = "roll.peak_error_deg"   # ranks the worst runs and is plotted against each dispersion

# Paths name a scalar of the scenario's TOML document (Scenario.to_toml), in its units:
# SI, angles in radians, disturbances in rad/s².
[[dispersions]]
path = "disturbance.inertia_error"    # the plant's inertia is (1 + e) times the model's
dist = "uniform"
low = -0.3
high = 0.3

[[dispersions]]
path = "disturbance.rate[0]"          # roll-rate disturbance, rad/s² (50 deg/s² = 0.873)
dist = "normal"
mean = 0.873
std = 0.1

[[dispersions]]
path = "steps[0].roll"                # the roll step, rad (5 to 15 deg, centred on 10)
dist = "truncnormal"
mean = 0.1745
std = 0.05
low = 0.0873
high = 0.2618

[[dispersions]]
path = "allocation"
dist = "choice"
values = ["saturation_aware", "pseudo_inverse"]
weights = [0.8, 0.2]
"""


# ---------------------------------------------------------------------- paths


def parse_path(text: str) -> tuple[str | int, ...]:
    """``"gusts[0].amplitude[1]"`` → ``("gusts", 0, "amplitude", 1)``; a ParameterError
    (field ``path``) if it is not a dotted path of names and ``[index]``."""
    tokens: list[str | int] = []
    pos = 0
    expect_name = True
    while pos < len(text):
        m = _PATH_TOKEN.match(text, pos)
        if m is None:
            break
        name, index, dot = m.groups()
        if name is not None:
            if not expect_name:
                break
            tokens.append(name)
            expect_name = False
        elif index is not None:
            if expect_name:
                break
            tokens.append(int(index))
        else:
            if expect_name:
                break
            expect_name = True
        pos = m.end()
    if pos != len(text) or expect_name or not tokens or not isinstance(tokens[0], str):
        raise ParameterError("path", f"must be a dotted path of keys and [index], like 'vehicle.inertia[0]', got {text!r}")
    return tuple(tokens)


def _get(container: Any, token: str | int) -> Any:
    if isinstance(token, int):
        return container[token]
    if isinstance(container, dict):
        return container[token]
    return getattr(container, token)


def read_path(obj: Any, path: Sequence[str | int]) -> Any:
    """The value at ``path`` in a scenario document or in a Scenario object (KeyError,
    IndexError, AttributeError or TypeError when it is not there)."""
    for token in path:
        obj = _get(obj, token)
    return obj


def set_path(doc: Any, path: Sequence[str | int], value: Any) -> None:
    parent = read_path(doc, path[:-1])
    parent[path[-1]] = value


def _describe_value(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    return type(value).__name__


# ---------------------------------------------------------------------- dispersions


_NORMAL = statistics.NormalDist()


@dataclass(frozen=True)
class Dispersion:
    """One dispersed scalar: ``path`` into the scenario document, ``dist`` one of
    :data:`DISTRIBUTIONS`, and its parameters (``values``/``weights`` for choice)."""

    path: str
    dist: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple[Any, ...] | None = None
    weights: tuple[float, ...] | None = None

    @property
    def tokens(self) -> tuple[str | int, ...]:
        return parse_path(self.path)

    def draw(self, rng: np.random.Generator) -> Any:
        """One value from ``rng`` (a Python float, int or str)."""
        if self.dist == "uniform":
            assert self.low is not None and self.high is not None
            return float(rng.uniform(self.low, self.high))
        if self.dist == "normal":
            assert self.mean is not None and self.std is not None
            return float(rng.normal(self.mean, self.std))
        if self.dist == "truncnormal":
            assert self.mean is not None and self.std is not None and self.low is not None and self.high is not None
            return _truncnormal(rng.random(), self.mean, self.std, self.low, self.high)
        if self.dist == "choice":
            assert self.values is not None
            if self.weights is None:
                k = int(rng.integers(len(self.values)))
            else:
                w = np.asarray(self.weights, dtype=np.float64)
                k = int(rng.choice(len(self.values), p=w / w.sum()))
            return self.values[k]
        return int(rng.integers(0, NOISE_SEED_MAX, dtype=np.int64, endpoint=True))


def _truncnormal(u: float, mean: float, std: float, low: float, high: float) -> float:
    """The inverse CDF of the normal (mean, std) truncated to [low, high] at u ∈ [0, 1),
    computed on the side of the mean where the tail probabilities keep their precision."""
    a, b = (low - mean) / std, (high - mean) / std
    if a > 0:  # both bounds above the mean: mirror, so that the CDF values are small
        return mean - std * _truncnormal_std(1.0 - u, -b, -a)
    return mean + std * _truncnormal_std(u, a, b)


def _truncnormal_std(u: float, a: float, b: float) -> float:
    pa, pb = _NORMAL.cdf(a), _NORMAL.cdf(b)
    p = pa + u * (pb - pa)
    p = min(max(p, math.nextafter(0.0, 1.0)), math.nextafter(1.0, 0.0))
    return min(max(_NORMAL.inv_cdf(p), a), b)


# ---------------------------------------------------------------------- specification


@dataclass(frozen=True)
class Where:
    """Names a spec key with its line, as the scenario TOML does."""

    text: str
    origin: str

    def __call__(self, path: Sequence[str | int]) -> str:
        dotted = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[")
        line = line_of(self.text, path) if self.text else None
        return f"{dotted} ({self.origin}, line {line})" if line else f"{dotted} ({self.origin})"



def whole_number(where: Where, path: list[str | int], value: Any, low: int, high: int) -> int:
    """A whole number of a specification file within ``low``..``high``."""
    return whole(where(path), value, low, high)


def _real(where: Where, path: list[str | int], value: Any) -> float:
    return toml_number(where(path), value)


def dispersion(where: Where, k: int, raw: Any, base_doc: dict[str, Any]) -> Dispersion:
    here: list[str | int] = ["dispersions", k]
    if not isinstance(raw, dict):
        raise ParameterError(where(here), f"must be a table [[dispersions]], got {type(raw).__name__}")
    if "path" not in raw:
        raise ParameterError(where(here), "needs a path (the scenario key to disperse, like 'vehicle.mass')")
    if "dist" not in raw:
        raise ParameterError(where(here), f"needs a dist, one of {', '.join(DISTRIBUTIONS)}")
    dist = raw["dist"]
    if not isinstance(dist, str) or dist not in DISTRIBUTIONS:
        raise ParameterError(where([*here, "dist"]), f"must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
    allowed = ("path", "dist", *DISTRIBUTIONS[dist])
    for key in raw:
        if key not in allowed:
            raise ParameterError(where([*here, key]), f"is not a parameter of {dist}; it takes {', '.join(allowed)}")
    if not isinstance(raw["path"], str):
        raise ParameterError(where([*here, "path"]), f"must be a string, got {type(raw['path']).__name__}")
    try:
        tokens = parse_path(raw["path"])
    except ParameterError as e:
        raise ParameterError(where([*here, "path"]), e.problem) from None
    if tokens[-1] in ("kind", "name", "description"):
        raise ParameterError(where([*here, "path"]), f"{raw['path']!r} is not a quantity that can be dispersed")
    try:
        base = read_path(base_doc, tokens)
    except (KeyError, IndexError, AttributeError, TypeError):
        raise ParameterError(
            where([*here, "path"]),
            f"{raw['path']!r} is not in the base scenario (a key of its TOML document, Scenario.to_toml; "
            f"a table such as [wind] must be in the base scenario to disperse its values)",
        ) from None
    if isinstance(base, (dict, list)):
        raise ParameterError(
            where([*here, "path"]), f"{raw['path']!r} is {_describe_value(base)}, not a scalar: address one element, like {raw['path']}[0]"
        )
    for name in DISTRIBUTIONS[dist]:
        if name not in raw and name != "weights":
            raise ParameterError(where(here), f"{dist} needs {name}")
    is_int = isinstance(base, int) and not isinstance(base, bool)
    is_real = isinstance(base, float)
    if dist in ("uniform", "normal", "truncnormal") and not is_real:
        raise ParameterError(
            where([*here, "dist"]), f"{dist} draws real numbers; {raw['path']!r} is {_describe_value(base)} (use choice)"
        )
    if dist == "seed" and not is_int:
        raise ParameterError(where([*here, "dist"]), f"seed draws whole numbers; {raw['path']!r} is {_describe_value(base)}")
    p: dict[str, Any] = {}
    for name in ("low", "high", "mean", "std"):
        if name in raw:
            p[name] = _real(where, [*here, name], raw[name])
    if "std" in p and p["std"] <= 0:
        raise ParameterError(where([*here, "std"]), f"must be > 0, got {p['std']!r}")
    if "low" in p and p["high"] <= p["low"]:
        raise ParameterError(where([*here, "high"]), f"must be greater than low ({p['low']!r}), got {p['high']!r}")
    if dist == "truncnormal":
        a, b = (p["low"] - p["mean"]) / p["std"], (p["high"] - p["mean"]) / p["std"]
        mass = _NORMAL.cdf(-a) - _NORMAL.cdf(-b) if a > 0 else _NORMAL.cdf(b) - _NORMAL.cdf(a)
        if not mass > 1e-12:
            raise ParameterError(where(here), f"low..high holds a probability of {mass:.3g} of the normal: move them nearer the mean")
    if dist == "choice":
        values = raw["values"]
        if not isinstance(values, list) or not values:
            raise ParameterError(where([*here, "values"]), "must be a non-empty array")
        for i, v in enumerate(values):
            ok = (isinstance(v, str) and isinstance(base, str)) or (
                not isinstance(v, bool) and (isinstance(v, int) if is_int else isinstance(v, (int, float)) and is_real)
            )
            if not ok:
                raise ParameterError(
                    where([*here, "values"]), f"[{i}] is {_describe_value(v)}; {raw['path']!r} is {_describe_value(base)}"
                )
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(where([*here, "values"]), f"[{i}] is NaN or infinite")
        p["values"] = tuple(float(v) if is_real else v for v in values)
        if "weights" in raw:
            w = raw["weights"]
            if not isinstance(w, list) or len(w) != len(values):
                raise ParameterError(where([*here, "weights"]), f"must be an array of {len(values)} numbers (one per value)")
            weights = tuple(_real(where, [*here, "weights"], x) for x in w)
            if min(weights) < 0 or not sum(weights) > 0:
                raise ParameterError(where([*here, "weights"]), "must not be negative and must not all be zero")
            if not math.isfinite(sum(weights)):
                raise ParameterError(where([*here, "weights"]), f"sum to more than a float holds ({weights!r}): "
                                     "scale them down (only their ratios count)")  # fmt: skip
            p["weights"] = weights
    return Dispersion(path=raw["path"], dist=dist, **p)


def support(d: Dispersion) -> tuple[tuple[str, Any], ...]:
    """The values that bound what ``d`` can draw, by the parameter that sets each: low and
    high of uniform and truncnormal, every value of a choice, the mean of a normal (its
    support is unbounded: a tail draw is checked when it is drawn). A seed draws only
    valid seeds."""
    if d.dist in ("uniform", "truncnormal"):
        return (("low", d.low), ("high", d.high))
    if d.dist == "normal":
        return (("mean", d.mean),)
    if d.dist == "choice":
        assert d.values is not None
        return tuple((f"values[{i}]", v) for i, v in enumerate(d.values))
    return ()


@dataclass(frozen=True)
class ModelSource:
    """Where the GP models of the model controllers come from: trained with ``seed`` on
    the base scenario's disturbance, or loaded from ``files`` (roll, pitch, yaw)."""

    seed: int | None = 0
    files: tuple[str, str, str] | None = None
    sha256: tuple[str, str, str] | None = None


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()




def base_scenario(where: Where, value: Any, spec_dir: Path) -> Scenario:
    if not isinstance(value, str):
        raise ParameterError(where(["scenario"]), "must be a named scenario or a scenario file FILE.toml")
    if value.lower().endswith(".toml"):
        path = Path(value) if Path(value).is_absolute() else spec_dir / value
        if not path.is_file():
            raise ParameterError(where(["scenario"]), f"{value!r} is not a readable scenario file (looked for {path})")
        return Scenario.from_toml(path)
    try:
        return scenarios.get(value)
    except (KeyError, ParameterError):
        raise ParameterError(
            where(["scenario"]), f"{value!r} is neither a named scenario ({', '.join(scenarios.names())}) nor a FILE.toml"
        ) from None


def model_source(where: Where, raw: Any, spec_dir: Path) -> ModelSource:
    if not isinstance(raw, dict):
        raise ParameterError(where(["models"]), "must be a table [models] with seed or files")
    for key in raw:
        if key not in ("seed", "files"):
            raise ParameterError(where(["models", key]), "is not a known key; known keys: files, seed")
    if "files" in raw:
        if "seed" in raw:
            raise ParameterError(where(["models", "seed"]), "and files exclude each other: train (seed) or load (files)")
        files = raw["files"]
        if not isinstance(files, list) or len(files) != 3 or not all(isinstance(f, str) for f in files):
            raise ParameterError(where(["models", "files"]), "must be 3 model files: roll, pitch, yaw (GaussianProcess.save)")
        paths = []
        for f in files:
            path = Path(f) if Path(f).is_absolute() else spec_dir / f
            if not path.is_file():
                raise ParameterError(where(["models", "files"]), f"{f!r} is missing (looked for {path})")
            try:
                GaussianProcess.load(path)
            except Exception as e:  # noqa: BLE001 - any unreadable model is the same input error
                raise ParameterError(where(["models", "files"]), f"{f!r} cannot be read: {e}") from None
            paths.append(str(path))
        return ModelSource(seed=None, files=(paths[0], paths[1], paths[2]),
                           sha256=tuple(file_sha256(Path(p)) for p in paths))  # type: ignore[arg-type]  # fmt: skip
    seed = whole_number(where, ["models", "seed"], raw.get("seed", 0), 0, SEED_MAX)
    return ModelSource(seed=seed)


