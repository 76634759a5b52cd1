"""The GP's input features: the one list in Python.

:data:`FEATURE_VARIANTS` pairs each name with its ``uam_core::estimator::Feature``
variant, in the order of ``Feature::ALL``: a feature's code (in the C ABI, in a model
file's digest) is its index here. :data:`FEATURES` are the names alone; a data set
(:mod:`uamgpr.learn.data`), a training context (:mod:`uamgpr.learn.model_file`) and the
exported firmware (:mod:`uamgpr.firmware.export`) all read them from here.

"command", "rate" and "moment" are those of the data set's axis; "moment_l", "moment_m",
"moment_n" the moment acting as the autopilot's model sees it (the allocated moments up
to the previous control step through the rotor lag).
"""

from __future__ import annotations

__all__ = ["DEFAULT_FEATURES", "FEATURES", "FEATURE_VARIANTS", "STRUCTURE_FEATURES", "feature_code"]

# TODO(lead): read from _core
FEATURE_VARIANTS: tuple[tuple[str, str], ...] = (
    ("u", "VelocityU"), ("v", "VelocityV"), ("w", "VelocityW"), ("phi", "Roll"), ("theta", "Pitch"),
    ("psi", "Yaw"), ("p", "RateP"), ("q", "RateQ"), ("r", "RateR"), ("phi_c", "RollCommand"),
    ("theta_c", "PitchCommand"), ("psi_c", "YawCommand"), ("command", "AxisCommand"), ("rate", "AxisRate"),
    ("moment_l", "MomentRoll"), ("moment_m", "MomentPitch"), ("moment_n", "MomentYaw"), ("moment", "AxisMoment"),
)  # fmt: skip
#: Every feature a data set can use, by name, in the core's order.
FEATURES: tuple[str, ...] = tuple(name for name, _ in FEATURE_VARIANTS)
#: Input features of eq. 38; "command" is the attitude command of the data set's axis.
DEFAULT_FEATURES = ("u", "v", "w", "phi", "theta", "psi", "command")
#: Structure-aware inputs: eq. 38's and the axis's rate and acting moment, so that the
#: moment-dependent part of the lumped disturbance with an inertia error,
#: M (1/I − 1/Î), is learnable.
STRUCTURE_FEATURES = ("u", "v", "w", "phi", "theta", "psi", "command", "rate", "moment")

_CODES = {name: i for i, name in enumerate(FEATURES)}


def feature_code(name: str) -> int:
    """The code of feature ``name`` (its index in ``Feature::ALL``)."""
    return _CODES[name]
