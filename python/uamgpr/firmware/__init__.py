"""Models into firmware and other tools: :mod:`~uamgpr.firmware.export` writes a trained
compensator as a C header and a Rust ``const`` module (the digest they carry is
:mod:`uamgpr.learn.integrity`'s); :mod:`~uamgpr.firmware.fmu` writes the autopilot as an
FMI 2.0 co-simulation FMU."""

from __future__ import annotations

from .export import HEADER_NAME, RUST_NAME, export_compensator
from .fmu import build_fmu, find_binary

__all__ = ["HEADER_NAME", "RUST_NAME", "build_fmu", "export_compensator", "find_binary"]
