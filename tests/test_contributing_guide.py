"""The contributing guide (docs/contributing.md) names files that exist (a moved module
must move its line)."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_every_file_the_contributing_guide_names_exists():
    text = (REPO / "docs" / "contributing.md").read_text(encoding="utf-8")
    guide = text.split("## Contributing: where a change goes", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in guide.splitlines() if line.startswith("| a new")]
    assert len(rows) == 4, rows  # integrator, reward term, task, baseline agent
    named = 0
    for row in rows:
        folder = None
        for path in re.findall(r"`([\w./*-]+\.(?:py|yml|md)|[\w./-]+/)`", row):
            if "/" in path:
                target = REPO / path
                folder = target if path.endswith("/") else target.parent
            elif folder is not None:  # a bare file name: beside the last path named
                target = folder / path
            else:
                continue
            assert target.exists(), f"the contributing guide names {path}: not found"
            named += 1
    assert named >= 12
