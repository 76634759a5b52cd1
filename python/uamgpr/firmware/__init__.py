"""Models into firmware: :mod:`~uamgpr.firmware.export` writes a trained compensator as a
C header and a Rust ``const`` module (the digest they carry is
:mod:`uamgpr.learn.integrity`'s)."""

from __future__ import annotations

from .export import HEADER_NAME, RUST_NAME, export_compensator

__all__ = ["HEADER_NAME", "RUST_NAME", "export_compensator"]
