"""Exceptions raised by uamgpr. The native core raises these same classes."""

from __future__ import annotations

__all__ = ["UamgprError", "ParameterError", "SingularityError", "KernelMatrixError", "ModelFileError"]


class UamgprError(Exception):
    """Base class of every uamgpr error."""


class ParameterError(UamgprError, ValueError):
    """An input is invalid: the message names the field and the problem."""


class SingularityError(ParameterError):
    """The attitude is beyond the Euler-angle autopilot's limit (|roll| or |pitch| > 85 deg)."""


class KernelMatrixError(ParameterError):
    """The GP kernel matrix K + σ_n²I is not positive definite even with jitter; the
    message says what to change (noise floor, duplicate inputs)."""


class ModelFileError(UamgprError, ValueError):
    """A saved model file is truncated, edited, of an unknown version or inconsistent."""
