"""The README's result tables are the committed result files' tables, never typed by hand:
every ``<!-- results:NAME -->`` block equals what ``scripts/results_tables.py`` renders from
``docs/results/``. A stale table (the file regenerated, the README not) fails here; the fix is
``python scripts/results_tables.py --write``."""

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


def test_every_readme_result_block_is_generated_from_its_file():
    mod = _tables()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    names = [m.group("name") for m in mod.BLOCK.finditer(text)]
    assert sorted(names) == sorted(mod.TABLES), names  # every table shown, none unknown
    assert mod.rewrite(text) == text, "stale: run python scripts/results_tables.py --write"


def test_a_changed_file_or_block_is_caught(tmp_path):
    mod = _tables()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = next(mod.BLOCK.finditer(text))
    edited = text[: m.start("body")] + "| a hand-typed row |\n" + text[m.end("body") :]
    assert mod.rewrite(edited) != edited
    with pytest.raises(KeyError, match="no table"):
        mod.rewrite("<!-- results:bogus -->\nx\n<!-- /results -->")
