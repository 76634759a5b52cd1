"""The condition table of docs/flight-conditions.md is what ``run_case`` measures (issue 18:
the documentation and the tool must not contradict each other). Each row names a scenario,
an axis and a metric; each controller's figure must be the measured value to the digits
printed."""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import pytest

from uamgpr.reproduce import run_case

DOC = Path(__file__).resolve().parent.parent / "docs" / "flight-conditions.md"
HEADER = "| scenario | what it shows | axis | metric |"


def rows() -> tuple[list[str], list[list[str]]]:
    """The controllers of the table's header and its rows (cells stripped)."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(HEADER))
    table = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        table.append([c.strip() for c in line.strip().strip("|").split("|")])
    return table[0][4:], table[2:]


@cache
def measured(scenario: str, controllers: tuple[str, ...]) -> dict[str, dict[str, dict[str, float]]]:
    return run_case(scenario, controllers=("nominal", *controllers)).metrics  # type: ignore[return-value]


def agrees(printed: str, value: float) -> bool:
    """``printed`` is ``value`` to its significant digits (half a unit of the last one)."""
    mantissa = printed.lower().split("e")[0]
    digits = len(mantissa.replace("-", "").replace(".", "").lstrip("0")) or 1
    scale = 10 ** (math.floor(math.log10(abs(value))) - digits + 1) if value else 0.0
    return abs(float(printed) - value) <= 0.5 * scale * (1 + 1e-9)


def test_the_table_has_rows() -> None:
    controllers, table = rows()
    assert controllers == ["baseline", "observer_fast", "indi", "truth"]
    assert len(table) >= 6


@pytest.mark.parametrize("row", rows()[1], ids=lambda r: f"{r[0].strip('`')}-{r[2]}-{r[3]}")
def test_each_figure_is_what_run_case_measures(row: list[str]) -> None:
    controllers, _ = rows()
    scenario, axis, metric = row[0].strip("`"), row[2], row[3]
    m = measured(scenario, tuple(controllers))
    for c, printed in zip(controllers, row[4:]):
        value = m[c][axis][metric]
        assert agrees(printed, value), f"{scenario} {axis} {metric} {c}: the table says {printed}, run_case {value:.4g}"
