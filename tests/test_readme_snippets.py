"""Every python block of the README and of the docs' pages runs as written, each in a fresh
interpreter (a snippet that rots fails here, not in a newcomer's first hour); the README stays
a front door of at most 250 lines."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
BLOCKS = [
    (page.relative_to(REPO), block)
    for page in PAGES
    for block in re.findall(r"^```python\n(.*?)^```", page.read_text(), re.M | re.S)
]


def test_the_pages_have_their_snippets():
    assert len(BLOCKS) >= 4
    assert len((REPO / "README.md").read_text().splitlines()) <= 250


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", BLOCKS[index][1]],
        cwd=tmp_path,  # outside the checkout: the package comes from PYTHONPATH (this tree)
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, (
        f"README python block {index + 1}:\n{BLOCKS[index]}\n{proc.stderr[-3000:]}"
    )


def test_the_quick_start_prints_what_the_readme_says(tmp_path, capsys):
    from tether_gym.quickstart import main

    text = (REPO / "README.md").read_text()
    after = text.split("`python scripts/quickstart.py` does", 1)[1]
    shown = re.search(r"```\n(.*?)```", after, re.S).group(1).strip().splitlines()
    assert main(["--out", str(tmp_path)]) in (0, None)
    printed = capsys.readouterr().out.strip().splitlines()
    assert printed[: len(shown)] == shown
    assert (tmp_path / "deploy_frame.png").stat().st_size > 10_000
