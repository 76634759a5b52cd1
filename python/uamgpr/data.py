"""Re-exports, for scripts that import ``uamgpr.data``: the module is now
:mod:`uamgpr.learn.data`."""

from __future__ import annotations

from .learn.data import (
    AXES,
    AxisDataset,
    DEFAULT_FEATURES,
    FEATURES,
    PaperDataset,
    STRUCTURE_FEATURES,
    acting_moment,
    paper_dataset,
)

__all__ = [
    "AXES",
    "AxisDataset",
    "DEFAULT_FEATURES",
    "FEATURES",
    "PaperDataset",
    "STRUCTURE_FEATURES",
    "acting_moment",
    "paper_dataset",
]
