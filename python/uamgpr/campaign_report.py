"""Re-exports, for scripts that import ``uamgpr.campaign_report``: the module is now
:mod:`uamgpr.campaign.report`."""

from __future__ import annotations

from .campaign.report import (
    PAIRED_METRICS,
    REPORT_NAME,
    paired,
    report_markdown,
    statistics,
    worst_runs,
    write_report,
)

__all__ = ["PAIRED_METRICS", "REPORT_NAME", "paired", "report_markdown", "statistics", "worst_runs", "write_report"]
