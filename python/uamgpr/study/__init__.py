"""The paper's study: :mod:`~uamgpr.study.reproduce` (train, fly every case with every
controller, metrics) and :mod:`~uamgpr.study.plotting` (its figures; matplotlib is
optional and imported only when a figure is drawn)."""

from __future__ import annotations

from .reproduce import CaseResult, run_case

__all__ = ["CaseResult", "run_case"]
