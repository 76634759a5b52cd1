"""Monte Carlo campaigns: dispersed flights by the thousand, resumable and replayable.

The package (see :mod:`uamgpr.campaign.campaign` for the whole story):

* :mod:`~uamgpr.campaign.spec`: dispersions, paths, the specification file's keys;
* :mod:`~uamgpr.campaign.campaign`: :class:`Campaign` and its SQLite :class:`Store`;
* :mod:`~uamgpr.campaign.run`: what a worker flies and records, and a stored run flown
  again (:func:`replay_run`);
* :mod:`~uamgpr.campaign.executors`: local pools and any ``Executor``;
* :mod:`~uamgpr.campaign.table`: the per-run table, CSV and Parquet;
* :mod:`~uamgpr.campaign.report`: statistics, paired comparison, figures;
* :mod:`~uamgpr.campaign.report_html`: the report as one self-contained HTML page, with
  the flight reports of its worst runs (needs bokeh).

Every name of the former ``uamgpr.campaign`` module is here.
"""

from __future__ import annotations

from .campaign import MODELS_DIR, STORE_NAME, Campaign, Store, load_table
from .run import Replay, RunRecord, fly_batch, fly_metrics, fly_run, reduced_metrics, reduction, replay_run
from .spec import DISTRIBUTIONS, EXAMPLE_SPEC, Dispersion, ModelSource, parse_path, read_path
from .table import METRICS, CampaignTable, metric_columns, write_table

__all__ = [
    "DISTRIBUTIONS",
    "EXAMPLE_SPEC",
    "METRICS",
    "MODELS_DIR",
    "STORE_NAME",
    "Campaign",
    "CampaignTable",
    "Dispersion",
    "ModelSource",
    "Replay",
    "RunRecord",
    "Store",
    "fly_batch",
    "fly_metrics",
    "fly_run",
    "load_table",
    "metric_columns",
    "parse_path",
    "read_path",
    "reduced_metrics",
    "reduction",
    "replay_run",
    "write_table",
]
