"""The documentation site builds with warnings as errors, and a task page, opened in headless
Chromium (Debian's package), renders its observation table (``-m docs``; the README's
``setup:docs`` command runs it)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.docs


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("sphinx", reason='the docs extra: pip install -e ".[docs]"')
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            "docs",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail("no Chromium: the docs group needs Debian's chromium (apt-get install chromium)")


def test_a_task_page_renders_its_observation_table_in_a_browser(site):
    page = site / "tasks" / "deploy.html"
    proc = subprocess.run(
        [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", page.as_uri()],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = proc.stdout
    tables = re.findall(r"<table.*?</table>", dom, re.S)
    observation = [t for t in tables if "Observation" in t and "balloon altitude" in t]
    assert observation, "the rendered task page has no observation table"
    rows = re.findall(r"<tr", observation[0])
    assert len(rows) >= 19  # the header and the 18 declared components
    assert "4 .. 3+N" in observation[0]
    assert any("tension_winch_n" in t for t in tables)  # the info keys table


def test_every_page_is_in_the_site(site):
    for page in ("index", "getting-started", "tasks", "baselines", "api", "changelog"):
        assert (site / f"{page}.html").is_file(), page
    assert "SystemConfig" in (site / "api.html").read_text(encoding="utf-8")
