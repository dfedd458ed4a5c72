"""The result tables of the README and the docs' pages are the committed result files' tables,
never typed by hand: every ``<!-- results:NAME -->`` block equals what
``scripts/results_tables.py`` renders from ``docs/results/``. A stale table (the file
regenerated, the page not) fails here; the fix is ``python scripts/results_tables.py --write``."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tables():
    spec = importlib.util.spec_from_file_location(
        "results_tables", ROOT / "scripts/results_tables.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_result_block_is_generated_from_its_file():
    mod = _tables()
    shown = []
    for page in mod.pages():
        text = page.read_text(encoding="utf-8")
        shown += [m.group("name") for m in mod.BLOCK.finditer(text)]
        assert mod.rewrite(text) == text, (
            f"{page.name} stale: run scripts/results_tables.py --write"
        )
    assert sorted(set(shown)) == sorted(mod.TABLES), shown  # every table shown, none unknown
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "<!-- results:baselines-summary -->" in readme  # the front door's short table


def test_a_changed_file_or_block_is_caught(tmp_path):
    mod = _tables()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = next(mod.BLOCK.finditer(text))
    edited = text[: m.start("body")] + "| a hand-typed row |\n" + text[m.end("body") :]
    assert mod.rewrite(edited) != edited
    with pytest.raises(KeyError, match="no table"):
        mod.rewrite("<!-- results:bogus -->\nx\n<!-- /results -->")
