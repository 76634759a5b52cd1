"""The GP's input features, as the core lists them (``_core.FEATURE_VARIANTS``).

:data:`FEATURE_VARIANTS` pairs each name with its ``uam_core::estimation::Feature``
variant, in the order of ``Feature::ALL``: a feature's code (in the C ABI, in a model
file's digest) is its index here. :data:`FEATURES` are the names alone; a data set
(:mod:`uamgpr.learn.data`), a training context (:mod:`uamgpr.learn.model_file`) and the
exported firmware (:mod:`uamgpr.firmware.export`) all read them from here.

"command", "rate" and "moment" are those of the data set's axis; "moment_l", "moment_m",
"moment_n" the moment acting as the autopilot's model sees it (the allocated moments up
to the previous control step through the rotor lag).
"""

from __future__ import annotations

from .. import _core

__all__ = ["DEFAULT_FEATURES", "FEATURES", "FEATURE_VARIANTS", "STRUCTURE_FEATURES", "feature_code"]

#: (name, ``Feature`` variant) per feature, in the core's order (``Feature::ALL``): the core
#: owns the list, this reads it.
FEATURE_VARIANTS: tuple[tuple[str, str], ...] = tuple((name, variant) for name, variant in _core.FEATURE_VARIANTS)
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
