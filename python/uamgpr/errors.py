"""Exceptions raised by uamgpr. The native core raises these same classes."""

from __future__ import annotations

__all__ = [
    "UamgprError",
    "ParameterError",
    "SingularityError",
    "KernelMatrixError",
    "ModelFileError",
    "DivergenceError",
]


class UamgprError(Exception):
    """Base class of every uamgpr error."""


class ParameterError(UamgprError, ValueError):
    """An input is invalid. ``field`` names it (``"inertia[1]"``, ``"turbulence.altitude"``,
    a TOML key) and ``problem`` says what is wrong (``"must be strictly positive"``); the
    message is ``f"{field} {problem}"``. Branch on ``field``, not on the text. uamgpr
    (Python and the core) always raises the two-argument form; checks live in
    :mod:`uamgpr.validation`.

    ``ParameterError(message)`` with one argument is kept for code of earlier releases
    that raises it: the field is then the message's first word."""

    field: str
    problem: str

    def __init__(self, field: str, problem: str | None = None) -> None:
        if problem is None:
            field, _, problem = field.partition(" ")
        self.field = field
        self.problem = problem
        super().__init__(f"{field} {problem}".rstrip())

    def __reduce__(self) -> tuple[type[ParameterError], tuple[str, str]]:
        return (type(self), (self.field, self.problem))


class SingularityError(ParameterError):
    """The attitude is beyond the Euler-angle autopilot's limit (|roll| or |pitch| > 85 deg)."""


class KernelMatrixError(ParameterError):
    """The GP kernel matrix K + σ_n²I is not positive definite even with jitter; the
    message says what to change (noise floor, duplicate inputs)."""


class ModelFileError(UamgprError, ValueError):
    """A saved model file is truncated, edited, of an unknown version or inconsistent."""


class DivergenceError(UamgprError, RuntimeError):
    """A flight diverged: the message says which part of the plant state became NaN or
    infinite, and when."""
