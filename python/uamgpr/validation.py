"""Every input check of the Python package, in one place.

The flight conditions (:mod:`uamgpr.sim.conditions`) are validated by the core, once,
when their native configuration is built: only the type and shape checks Python needs
before converting units (:func:`number`, :func:`reals3`) and the checks of what the core
cannot see (a ``Wind`` where a ``Wind`` is needed, a name) are made here for them.

Each check takes the *field* it checks (an argument name, ``"turbulence.altitude"``, a
TOML key with its line, a command-line option) and raises
:class:`~uamgpr.errors.ParameterError` ``(field, problem)``: the message is
``f"{field} {problem}"`` and ``.field`` names what to fix. Nothing else in the package
checks a number, a shape, a range or a seed by hand.

Two message styles, kept because users (and the tests) match on them:

* **flight conditions and specification files** (:func:`number`, :func:`finite`,
  :func:`vec3`, :func:`whole`, :func:`toml_number`): ``is NaN or infinite``,
  ``must be within 1..10000``, ``must be a whole number``, as a scenario or campaign
  file has always reported them;
* **the learning API and model files** (:func:`real`, :func:`integer`, :func:`flag`,
  :func:`real_array`, :func:`bounds`, ...): ``must be finite, got inf``,
  ``must be in 0 … 1000``, with the offending value and its type.

Seeds (:data:`SEED_MAX`, :func:`seed`)
    One bound for every seed a user gives a study or a campaign: ``uamgpr reproduce
    --seed``, :func:`uamgpr.reproduce.run_case`, ``uamgpr simulate --seed``, a campaign's
    ``seed`` and ``[models] seed``: 0 … 2³¹ − 1. Why: a study seed ``s`` seeds the GP of
    axis i (0, 1, 2) with ``s + i`` and numpy's ``RandomState`` takes 0 … 2³² − 1, so
    ``s`` must stay 2 below that; 2³¹ − 1 is the tightest bound that is correct on every
    path (it also fits a signed 32-bit integer). Two bounds are not ours and stay:
    :class:`uamgpr.GaussianProcess` accepts numpy's own 0 … 2³² − 1
    (:data:`RANDOM_STATE_SEED_MAX`, a single model has no axis offset), and the noise
    seeds of turbulence and sensors, and a campaign's per-run seeds, are 0 … 2⁶³ − 1
    (:data:`NOISE_SEED_MAX`: the core takes a u64, TOML and SQLite hold a signed 64-bit
    integer).

Rotors (:data:`ROTORS`, :func:`rotor`)
    At the Python API a rotor is a *number* 1 … 8, as in the paper and the rotor layout of
    docs/parameters.md: ``Scenario.failed_rotors``, ``RotorFault.rotor``,
    ``Allocator.failed_rotors``, ``Autopilot.failed_rotors``, a campaign's
    ``events[0].rotor``. Arrays with one entry per rotor (``SimulationResult.throttle``'s
    columns, ``Allocation.throttle``, ``Allocator.health``, ``with_rotor_health``) are
    in rotor order, so rotor k is index k − 1 (:func:`rotor_index`). The core numbers
    rotors 0 … 7; the binding converts, and no Python caller sees a 0-based rotor number.
"""

from __future__ import annotations

import math
import numbers
import reprlib
from collections.abc import Iterable
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import ParameterError

__all__ = [
    "NOISE_SEED_MAX",
    "RANDOM_STATE_SEED_MAX",
    "ROTORS",
    "SEED_MAX",
    "bounds",
    "check_type",
    "choice",
    "describe",
    "finite",
    "flag",
    "integer",
    "integer_in",
    "is_real_scalar",
    "items",
    "noise_seed",
    "number",
    "position",
    "real",
    "real_array",
    "reals3",
    "rotor",
    "rotor_index",
    "seed",
    "toml_number",
    "vec3",
    "whole",
]

FloatArray = npt.NDArray[np.float64]
Vec3 = tuple[float, float, float]

#: Largest seed of a study or campaign (module docs, "Seeds").
SEED_MAX = 2**31 - 1
#: Largest seed of one :class:`uamgpr.GaussianProcess` (numpy's ``RandomState``).
RANDOM_STATE_SEED_MAX = 2**32 - 1
#: Largest noise seed (turbulence, sensors, a campaign run's seed): a signed 64-bit integer.
NOISE_SEED_MAX = 2**63 - 1
#: Rotor numbers at the Python API (module docs, "Rotors").
ROTORS = range(1, _core.NUM_ROTORS + 1)


# ---------------------------------------------------------------------- flight conditions, files


def number(field: str, value: Any) -> float:
    """A real number (int or float, numpy's too; not bool, complex, str or bytes)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(field, f"must be a real number, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:
        raise ParameterError(field, f"is too large for a float, got {describe(value)}") from None


def finite(field: str, value: Any, *, low: float | None = None, high: float | None = None,
           strict_low: bool = False) -> float:  # fmt: skip
    """A finite real number, ``> low`` when ``strict_low`` else ``>= low``, and ``<= high``."""
    v = number(field, value)
    if not math.isfinite(v):
        raise ParameterError(field, "is NaN or infinite")
    if low is not None and (v <= low if strict_low else v < low):
        raise ParameterError(field, f"must be {'>' if strict_low else '>='} {low}, got {v!r}")
    if high is not None and v > high:
        raise ParameterError(field, f"must be <= {high}, got {v!r}")
    return v


def items(field: str, value: Any, what: str) -> tuple[Any, ...]:
    """The items of ``value``, a list of ``what`` ("StepCommand", "3 real numbers"): any
    iterable but a string, bytes or a mapping, unchecked."""
    if isinstance(value, (str, bytes, bytearray, dict)) or not isinstance(value, Iterable):
        raise ParameterError(field, f"must be a list of {what}, got {type(value).__name__}")
    try:
        return tuple(value)
    except TypeError as e:  # a 0-d array is Iterable but cannot be iterated
        raise ParameterError(field, f"must be a list of {what}, got {type(value).__name__}: {e}") from None


def _three(field: str, value: Any) -> list[Any]:
    """The three items of ``value`` (a sequence of 3: not a string), unchecked."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ParameterError(field, f"must be 3 real numbers, got {type(value).__name__}")
    three = list(items(field, value, "3 real numbers"))
    if len(three) != 3:
        raise ParameterError(field, f"must be 3 real numbers, got {len(three)}")
    return three


def vec3(field: str, value: Any) -> Vec3:
    """Three finite real numbers (``field[i]`` names a bad one)."""
    x, y, z = (finite(f"{field}[{i}]", v) for i, v in enumerate(_three(field, value)))
    return (x, y, z)


def reals3(field: str, value: Any) -> Vec3:
    """Three real numbers (Python or numpy, not bool), *not* checked finite: the shape and
    type check Python needs before converting units (degrees to radians) and handing the
    values to the core, whose validation then names a bad component (``field[i]``)."""
    x, y, z = (number(f"{field}[{i}]", v) for i, v in enumerate(_three(field, value)))
    return (x, y, z)


def whole(field: str, value: Any, low: int, high: int) -> int:
    """A whole number (Python or numpy, not bool) within ``low``..``high``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(field, f"must be a whole number, got {type(value).__name__}")
    if not low <= int(value) <= high:
        raise ParameterError(field, f"must be within {low}..{high}, got {int(value)}")
    return int(value)


def toml_number(field: str, value: Any) -> float:
    """A finite number as a TOML document holds it (int or float, not bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(field, f"must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise ParameterError(field, "is NaN or infinite")
    return float(value)


def noise_seed(field: str, value: Any) -> int:
    """A noise seed, 0 … :data:`NOISE_SEED_MAX`."""
    return whole(field, value, 0, NOISE_SEED_MAX)


def rotor(field: str, value: Any) -> int:
    """A rotor number, 1 … 8 (module docs, "Rotors")."""
    return whole(field, value, ROTORS.start, ROTORS.stop - 1)


def rotor_index(rotor_number: int) -> int:
    """The index of rotor ``rotor_number`` (1 … 8) in an array with one entry per rotor."""
    return rotor_number - 1


def check_type(field: str, value: Any, cls: type | tuple[type, ...]) -> None:
    """``value`` is an instance of ``cls``."""
    if not isinstance(value, cls):
        want = cls.__name__ if isinstance(cls, type) else " or ".join(c.__name__ for c in cls)
        raise ParameterError(field, f"must be a {want}, got {type(value).__name__}")


# ---------------------------------------------------------------------- learning API, model files

_short = reprlib.Repr()
_short.maxstring = 40
_short.maxother = 40


def describe(value: object) -> str:
    """A short ``repr`` of ``value`` and its type, for messages."""
    return f"{_short.repr(value)} ({type(value).__name__})"


def is_real_scalar(value: object) -> bool:
    """An int or float (Python or numpy), not bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def real(
    field: str, value: object, *, minimum: float | None = None, strict: bool = False, maximum: float | None = None
) -> float:
    """A finite real number (int or float, not bool), ``> minimum`` when ``strict``
    else ``>= minimum``, and ``<= maximum``."""
    if not is_real_scalar(value):
        raise ParameterError(field, f"must be a real number, got {describe(value)}")
    try:
        x = float(cast(float, value))
    except (OverflowError, ValueError):
        raise ParameterError(field, f"is too large for a float, got {describe(value)}") from None
    if not math.isfinite(x):
        raise ParameterError(field, f"must be finite, got {x!r}")
    if minimum is not None and (x <= minimum if strict else x < minimum):
        raise ParameterError(field, f"must be {'>' if strict else '>='} {minimum:g}, got {x!r}")
    if maximum is not None and x > maximum:
        raise ParameterError(field, f"must be <= {maximum:g}, got {x!r}")
    return x


def integer(field: str, value: object, low: int, high: int) -> int:
    """An integer (Python or numpy, not bool) in ``low`` … ``high``."""
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)):
        raise ParameterError(field, f"must be an integer, got {describe(value)}")
    i = int(value)
    if not low <= i <= high:
        raise ParameterError(field, f"must be in {low} … {high}, got {i}")
    return i


def integer_in(field: str, value: object, low: int, high: int, why: str = "") -> int:
    """An integer (not bool) in ``low`` … ``high``, one message for every failure
    (``why`` is added after the range, e.g. " (the core GP's capacity)")."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or not low <= int(value) <= high:
        raise ParameterError(field, f"must be an integer in {low} … {high}{why}, got {value!r}")
    return int(value)


def seed(field: str, value: object) -> int:
    """A seed of a study or campaign, 0 … :data:`SEED_MAX` (module docs, "Seeds")."""
    return integer_in(field, value, 0, SEED_MAX)


def flag(field: str, value: object) -> bool:
    """True or False (numpy's too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(field, f"must be True or False, got {describe(value)}")
    return bool(value)


def choice(field: str, value: object, choices: tuple[str, ...]) -> str:
    """One of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(field, f"must be {' or '.join(repr(c) for c in choices)}, got {describe(value)}")
    return value


def bounds(field: str, value: object, limits: tuple[float, float]) -> tuple[float, float]:
    """A pair (low, high) of reals within ``limits`` with low <= high."""
    items: list[object] | None = None
    if isinstance(value, (tuple, list)):
        items = list(value)
    elif isinstance(value, np.ndarray) and value.ndim == 1:
        items = list(value)
    if items is None or len(items) != 2:
        raise ParameterError(field, f"must be a pair (low, high) with 0 < low <= high, got {describe(value)}")
    lo = real(f"{field}[0]", items[0], minimum=0.0, strict=True)
    hi = real(f"{field}[1]", items[1], minimum=0.0, strict=True)
    low, high = limits
    for k, v in enumerate((lo, hi)):
        if not low <= v <= high:
            raise ParameterError(f"{field}[{k}]", f"must be in [{low:g}, {high:g}] (normalised units), got {v!r}")
    if lo > hi:
        raise ParameterError(field, f"must be (low, high) with low <= high, got ({lo!r}, {hi!r})")
    return lo, hi


def position(shape: tuple[int, ...], flat: int) -> str:
    """Where the element of flat index ``flat`` is in an array of ``shape``, in words."""
    if len(shape) == 2:
        return f"row {flat // shape[1]}, column {flat % shape[1]}"
    if len(shape) == 1:
        return f"index {flat}"
    return "its value"


def real_array(field: str, value: object, ndim: int, *, max_abs: float | None = None) -> FloatArray:
    """A float64 copy of ``value``: an array of ``ndim`` dimensions of integers or floats
    (not bool, complex, strings or objects), finite, and of magnitude ≤ ``max_abs``."""
    if isinstance(value, (str, bytes, bytearray, memoryview)):
        raise ParameterError(field, f"must be an array of real numbers, got {type(value).__name__}")
    try:
        a = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as e:
        raise ParameterError(field, f"must be an array of real numbers: {e}") from None
    if a.dtype.kind not in "iuf":
        what = {"c": "complex", "b": "bool", "O": "objects", "U": "strings", "S": "bytes"}.get(a.dtype.kind, str(a.dtype))
        raise ParameterError(field, f"must be an array of real numbers (int or float), got {what} (dtype {a.dtype})")
    if a.ndim != ndim:
        want = "2-D (n, d)" if ndim == 2 else "1-D"
        raise ParameterError(field, f"must be {want}, got shape {a.shape}")
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.array(a, dtype=np.float64, copy=True)
    ok = np.isfinite(out)
    if not ok.all():
        raise ParameterError(field, f"is NaN or infinite at {position(out.shape, int(np.argmin(ok)))}")
    if max_abs is not None and out.size:
        big = np.abs(out) > max_abs
        if big.any():
            k = int(np.argmax(big))
            raise ParameterError(
                field,
                f"has a value of magnitude {abs(out.flat[k]):.3g} at {position(out.shape, k)}, beyond "
                f"the supported {max_abs:g} (the normalisation squares deviations from the mean and would "
                "overflow); rescale the data",
            )
    return out
