"""The campaign's table: one row per run and controller (:class:`CampaignTable`), its
metric columns (:data:`METRICS` per axis), and CSV or Parquet output."""

from __future__ import annotations

import csv
import importlib
import io
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Protocol

from .._io import atomic_write
from ..sim.metrics import AXES

__all__ = ["METRICS", "CampaignTable", "build_table", "csv_cells", "metric_columns", "write_table"]

#: Metrics recorded per controller and axis (see :mod:`uamgpr.sim.metrics`); estimate RMSEs
#: only for controllers with an estimator, RMSE vs the disturbance-free flight for all but ``nominal``.
METRICS = (
    "steady_state_error_deg", "peak_error_deg", "rmse_vs_command_deg", "rmse_vs_disturbance_free_deg",
    "estimate_rmse_degs2", "estimate_rmse_first_s_degs2", "time_above_1deg_s", "control_effort_nm",
    "saturation_fraction",
)  # fmt: skip


class _Records(Protocol):
    """What :func:`build_table` reads of a run record."""

    @property
    def run_id(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def values(self) -> dict[str, Any]: ...
    @property
    def results(self) -> dict[str, dict[str, Any]]: ...


class _Columns(Protocol):
    """What :func:`build_table` reads of a campaign."""

    @property
    def dispersions(self) -> Sequence[Any]: ...
    @property
    def controllers(self) -> Sequence[str]: ...


def csv_cells(row: Sequence[Any]) -> list[Any]:
    """A table row as CSV cells: None empty, floats exactly (repr)."""
    return ["" if v is None else repr(v) if isinstance(v, float) else v for v in row]


@dataclass(frozen=True)
class CampaignTable:
    """Rows of equal length under ``columns`` (plain Python values; None where a metric
    does not apply or a run failed). ``to_csv()``, ``to_pandas()``, ``column(name)``."""

    columns: tuple[str, ...]
    rows: list[tuple[Any, ...]]

    def column(self, name: str) -> list[Any]:
        i = self.columns.index(name)
        return [r[i] for r in self.rows]

    def to_csv(self, f: IO[str] | None = None) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow(csv_cells(r))
        text = buf.getvalue()
        if f is not None:
            f.write(text)
        return text

    def to_pandas(self) -> Any:
        pd = importlib.import_module("pandas")
        return pd.DataFrame.from_records(self.rows, columns=list(self.columns))

    def __len__(self) -> int:
        return len(self.rows)


def metric_columns() -> list[str]:
    return [f"{axis}.{m}" for axis in AXES for m in METRICS]


def build_table(campaign: _Columns, records: Iterable[_Records]) -> CampaignTable:
    """The table of ``records`` (one row per record and controller of ``campaign``)."""
    paths = [d.path for d in campaign.dispersions]
    mcols = metric_columns()
    rows = []
    for rec in records:
        for name in campaign.controllers:
            res = rec.results.get(name, {"error": "not flown"})
            metrics = res.get("metrics")
            cells = [
                (metrics[col.split(".")[0]].get(col.split(".")[1]) if metrics else None) for col in mcols
            ]
            rows.append((rec.run_id, rec.seed, name, "ok" if metrics else "failed", res.get("error", ""),
                         *(rec.values.get(p) for p in paths), *cells))  # fmt: skip
    return CampaignTable(("run_id", "seed", "controller", "status", "error", *paths, *mcols), rows)



def write_table(table: CampaignTable, path: str | os.PathLike[str], fmt: str) -> Path:
    """Write ``table`` as CSV or Parquet (pandas and pyarrow), atomically."""
    if fmt == "csv":
        data = table.to_csv().encode()
    else:
        buf = io.BytesIO()
        table.to_pandas().to_parquet(buf, index=False)
        data = buf.getvalue()

    def write(f: IO[bytes]) -> None:
        f.write(data)

    return atomic_write(path, write)
