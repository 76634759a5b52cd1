"""The campaign page (docs/campaigns.md, the README's campaign section until issue 17):
its spec runs as written, and the report excerpt it shows is what the report says (bit
for bit: a campaign is deterministic)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from uamgpr.cli import main

PAGE = Path(__file__).resolve().parents[1] / "docs" / "campaigns.md"


def test_readme_campaign_spec_gives_the_report_shown(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    section = PAGE.read_text()
    assert section.startswith("# Monte Carlo campaigns\n")
    spec = re.search(r"```toml\n(.*?)```", section, flags=re.S)
    excerpt = re.search(r"```text\n(.*?)```", section, flags=re.S)
    assert spec and excerpt
    (tmp_path / "inertia.toml").write_text(spec.group(1))
    out = tmp_path / "mc"
    assert main(["campaign", "run", str(tmp_path / "inertia.toml"), "--out", str(out), "--workers", "2"]) == 0
    assert "500 runs stored" in capsys.readouterr().out
    assert main(["campaign", "report", str(out)]) == 0
    report = (out / "report" / "report.md").read_text()
    rows = [ln for ln in excerpt.group(1).splitlines() if re.match(r"\| [a-z0-9]", ln) and "metric |" not in ln and "run | seed" not in ln]
    assert len(rows) >= 7
    for row in rows:
        assert row in report, row
