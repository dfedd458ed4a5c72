"""The documentation's task pages are generated from the tasks' specs and the layouts
(``scripts/docs_pages.py``): a stale page (a task, a layout or a docstring changed, the page
not) fails here; the fix is ``python scripts/docs_pages.py --write``."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _pages():
    spec = importlib.util.spec_from_file_location("docs_pages", ROOT / "scripts/docs_pages.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_task_page_is_generated_from_its_spec():
    mod = _pages()
    pages = mod.pages()
    assert {p.name for p in pages} == {"deploy.md", "retrieve.md", "station.md", "mission.md"}
    for path, text in pages.items():
        assert path.read_text(encoding="utf-8") == text, f"{path.name}: run docs_pages.py --write"
        assert "| Num | Observation | Unit |" in text and "### Info keys" in text
        assert "\n    " not in text.split("## ", 1)[0]  # flush markdown, not an indented block


def test_the_site_lists_every_page():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    pages = {p.stem for p in (ROOT / "docs").glob("*.md")} - {"index"}
    toc = index.split("```{toctree}", 1)[1].split("```", 1)[0]
    assert pages == {line.strip() for line in toc.splitlines()[2:] if line.strip()}
