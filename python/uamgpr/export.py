"""Re-exports, for scripts that import ``uamgpr.export``: the module is now
:mod:`uamgpr.firmware.export`."""

from __future__ import annotations

from .firmware.export import (
    DTYPES,
    FEATURE_VARIANTS,
    HEADER_NAME,
    MAX_INPUTS,
    MAX_POINTS,
    RUST_NAME,
    core_parts,
    data_hash,
    export_compensator,
    posterior_parts,
)

__all__ = [
    "DTYPES",
    "FEATURE_VARIANTS",
    "HEADER_NAME",
    "MAX_INPUTS",
    "MAX_POINTS",
    "RUST_NAME",
    "core_parts",
    "data_hash",
    "export_compensator",
    "posterior_parts",
]
