"""The documentation site (issue 20): ``mkdocs build --strict`` builds every page of the
nav, the README among them with its links turned into the site's, and the API reference
from the package and its stubs (``Autopilot.step`` has its entry); in headless Chromium
(Debian's ``chromium``, which ``tests/check.sh`` installs under CI) the home page and the
API page of ``Autopilot`` render, non-blank."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                          capture_output=True, text=True, env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"})  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def test_every_page_is_built_and_the_api_has_the_autopilot_step(site: Path) -> None:
    pages = ["index.html", "readme/index.html", "tour/index.html", "survey/index.html", "benchmarks/index.html",
             "api/index.html", "api/autopilot/index.html", "changelog/index.html"]  # fmt: skip
    for page in pages:
        assert (site / page).is_file(), page
    api = (site / "api" / "autopilot" / "index.html").read_text(encoding="utf-8")
    assert 'id="uamgpr._core.Autopilot.step"' in api and "estimate → control → allocate →" in api
    # The docstrings' Sphinx roles are not shown as text (":class:" before the name).
    for page in (site / "api").glob("*/index.html"):
        assert not re.search(r":[a-z]+:<code>", page.read_text(encoding="utf-8")), page
    readme = (site / "readme" / "index.html").read_text(encoding="utf-8")
    assert 'href="../tour/"' in readme and "docs/tour.md" not in readme  # the README's links are the site's
    assert 'href="readme/"' in (site / "index.html").read_text(encoding="utf-8")


def _screenshot(url: str, path: Path) -> np.ndarray:
    import matplotlib.image

    subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--window-size=1280,900", "--virtual-time-budget=5000", f"--screenshot={path}", url],
                   capture_output=True, timeout=120, check=True)  # fmt: skip
    return np.asarray(matplotlib.image.imread(path))


@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Debian's chromium (tests/check.sh installs it under CI)")
def test_the_pages_render_in_headless_chromium(site: Path, tmp_path: Path) -> None:
    for page in ("index.html", "api/autopilot/index.html"):
        shot = _screenshot((site / page).as_uri(), tmp_path / (page.replace("/", "_") + ".png"))
        assert shot.shape[:2] == (900, 1280)
        # Not blank: text and the theme's header give contrast; a blank page has none.
        assert shot[..., :3].std() > 0.05, page
        assert (shot[..., :3].mean(axis=2) < 0.5).mean() > 0.01, page  # dark pixels: text
