"""The documentation's task pages, generated from the tasks' specs and the layouts.

    python scripts/docs_pages.py            # print which pages are stale
    python scripts/docs_pages.py --write    # rewrite docs/tasks/*.md

One page per registered task (``docs/tasks/<name>.md``): its id and summary, then its
environment docstring, which carries the task's own sections (description, start, options)
and the common ones (actions, the observation table and the info keys, both generated from
:mod:`tether_gym.layout` declarations, rewards, episode end, arguments, version history).
``tests/test_docs_pages.py`` fails when a page differs from what this writes.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PAGES = ROOT / "docs" / "tasks"


def _markdown(doc: str) -> str:
    """A docstring (first line flush, the rest indented) as markdown."""
    first, _, rest = doc.partition("\n")
    return (first.strip() + "\n" + textwrap.dedent(rest)).strip() + "\n"


def render(name: str) -> str:
    """The markdown of task ``name``'s page."""
    from tether_gym.envs.tether_env import _task_doc
    from tether_gym.tasks import get_task

    spec = get_task(name)
    head = (
        f"# {spec.env_id}\n\n{spec.summary[:1].upper()}{spec.summary[1:]}.\n\n"
        f'`gymnasium.make("{spec.env_id}")`, or `tether_gym.make_vec("{name}", num_envs)` '
        "for the batched vector environment. Generated from the task's spec and the layouts by "
        "`scripts/docs_pages.py`.\n\n"
    )
    return head + _markdown(_task_doc(name))


def pages() -> dict[Path, str]:
    """Every built-in task's page path and content."""
    from tether_gym.tasks.registry import _BUILTIN

    return {PAGES / f"{name}.md": render(name) for name in _BUILTIN}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite docs/tasks/*.md")
    args = ap.parse_args(argv)
    stale = 0
    for path, text in pages().items():
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current == text:
            continue
        stale += 1
        if args.write:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(ROOT)}")
        else:
            print(f"stale: {path.relative_to(ROOT)}")
    return 0 if args.write or not stale else 1


if __name__ == "__main__":
    raise SystemExit(main())
