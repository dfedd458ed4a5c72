"""The result tables of the README and the docs, generated from the committed result files
(never typed by hand), and the benchmark's table (``docs/results/benchmark.json``, written by
``scripts/benchmark.py --json``).

    python scripts/results_tables.py            # print every table
    python scripts/results_tables.py --write    # rewrite the marked blocks of every page

Each block of README.md and of the docs' pages (``docs/*.md``) between ``<!-- results:NAME -->``
and ``<!-- /results -->`` is the table :data:`TABLES` makes of its file in ``docs/results/``,
with the command and the date that made the file. ``tests/test_results_tables.py`` fails when a
block differs from its file, so a
table cannot drift from the measurements behind it. The files are written by the commands they
record (``scripts/evaluate.py --json docs/results/NAME.json.gz``, ``scripts/
outcome_convergence.py --json ...``: a ``.gz`` path is stored compact and gzipped).
"""

from __future__ import annotations

import argparse
import gzip
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "docs" / "results"
README = ROOT / "README.md"


def pages() -> list[Path]:
    """The files whose marked blocks are generated: the README and the docs' pages."""
    return [README, *sorted((ROOT / "docs").glob("*.md"))]


BLOCK = re.compile(r"(<!-- results:(?P<name>[\w.-]+) -->\n)(?P<body>.*?)(<!-- /results -->)", re.S)


def load(name: str) -> dict[str, Any]:
    """A committed result file's document (``NAME.json.gz``, or a small ``NAME.json``)."""
    gz = RESULTS / f"{name}.json.gz"
    if not gz.exists():
        return json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8"))
    with gzip.open(gz, "rt", encoding="utf-8") as fh:
        return json.load(fh)


def _provenance(doc: dict[str, Any]) -> str:
    date = doc.get("date", "")
    return f"Made with `{doc['command']}`" + (f" ({date})." if date else ".")


def _evaluation(task: str) -> Callable[[dict[str, Any]], str]:
    def table(doc: dict[str, Any]) -> str:
        from agents.base import ENV_IDS
        from agents.evaluation import SUITES, format_report

        t = doc["tasks"][task]
        which = f"suite {t['suite']} ({SUITES[t['suite']]} paired test episodes per percentile)"
        head = (
            f"{ENV_IDS[task]}, {which}, seed {t['seed']}{t.get('setting', '')}; 95 % intervals: "
            f"Wilson for rates, stratified bootstrap ({t['bootstrap']['reps']} reps) for means "
            "and IQMs:"
        )
        return f"{head}\n\n{format_report(t)}\n\n{_provenance(doc)}"

    return table


def _summary(doc: dict[str, Any]) -> str:
    """One row per agent and task over all percentiles: the README's short table."""
    lines = [
        "| task | agent | episodes | success | breaks | return IQM |",
        "|---|---|---|---|---|---|",
    ]
    for task in ("deploy", "retrieve"):
        t = doc["tasks"][task]
        for name, res in t["agents"].items():
            s = res["all"]["summary"]
            ok, br, r = s["success"], s["breaks"], s["intervals"]["return"]
            lines.append(
                f"| {task} | {name} | {s['n_episodes']} | {ok['rate']:.0%} "
                f"[{ok['low'] * 100:.0f}, {ok['high'] * 100:.0f}] | {br['rate']:.0%} "
                f"[{br['low'] * 100:.0f}, {br['high'] * 100:.0f}] | {r['iqm']:.1f} "
                f"[{r['iqm_low']:.1f}, {r['iqm_high']:.1f}] |"
            )
    pcts = ", ".join(
        f"{task} {' / '.join(f'p{p:g}' for p in doc['tasks'][task]['percentiles'])}"
        for task in ("deploy", "retrieve")
    )
    head = (
        f"Every wind percentile together ({pcts}), gusts on, 95 % intervals (Wilson for rates, "
        "stratified bootstrap for the IQM):"
    )
    return f"{head}\n\n" + "\n".join(lines) + f"\n\n{_provenance(doc)}"


def _ladder(task: str) -> Callable[[dict[str, Any]], str]:
    """A task's ladder (``python -m agents.evaluation.merge``): the leaderboard of normalized
    scores, the full table, and the command of every part it was merged from."""

    def table(doc: dict[str, Any]) -> str:
        from agents.base import ENV_IDS
        from agents.evaluation import format_report

        t = doc["tasks"][task]
        pcts = ", ".join(f"p{p:g}" for p in t["percentiles"])
        head = (
            f"{ENV_IDS[task]}, {pcts}, the test split's paired episodes of suite {t['suite']} "
            f"(seed {t['seed']}, {len(t['seeds'])} per percentile), gusts on:"
        )
        parts = "\n".join(f"- `{c}`" for c in t.get("merged_from", []) if c)
        return f"{head}\n\n{format_report(t)}\n\nMerged from:\n\n{parts}\n\n{_provenance(doc)}"

    return table


def _convergence(doc: dict[str, Any]) -> str:
    from agents.convergence import format_agreement

    return f"{format_agreement(doc['tasks'])}\n\n{_provenance(doc)}"


def _measured(row: dict[str, Any]) -> str:
    v, key = row["measured"], row["key"]
    if key.endswith("_rel_err"):
        return f"{v:.1e}"
    if key == "import_s":
        return f"{v:.2f} s"
    if key == "render_frame_ms":
        return f"{v:.1f} ms"
    return f"{v:.3f}x" if key == "single_env_vs_cartpole" else f"{v:.2f}x"


def _benchmark(doc: dict[str, Any]) -> str:
    """The benchmark's table (``scripts/benchmark.py --json``): each measure, its target,
    the value measured and whether it met it; the raw rates under it."""
    load = doc.get("load_before")
    where = f"{doc['machine']}, {doc['clock']}" + (
        f", load {load:.1f} at the start" if load is not None else ""
    )
    lines = [
        f"{'Quick run' if doc['quick'] else 'Full run'} on {where}; every ratio from this one "
        "run, side by side:",
        "",
        "| measure | target | measured | met |",
        "| --- | --- | --- | --- |",
    ]
    for row in doc["table"]:
        met = "yes" if row["met"] else "**no**"
        lines.append(f"| {row['measure']} | {row['target']} | {_measured(row)} | {met} |")
    single, vep = doc["single_env"]["both"], doc["vector_episodes"]["both"]
    lines += [
        "",
        f"CartPole-v1 {doc['cartpole_steps_per_s']:,.0f} steps/s; a tether_gym environment "
        f"through `gym.make` {single['steps_per_s']:,.0f} steps/s (whole episodes of both "
        f"tasks); the native vector environment ({doc['vector_num_envs']:,} environments) "
        f"{doc['vector_steps_per_s']:,.0f} environment steps/s from launch, "
        f"{vep['env_steps_per_s']:,.0f} over whole episodes and "
        f"{doc['vector_noisy_steps_per_s']:,.0f} under a command that changes every step; "
        f"SB3 PPO {doc['ppo_fps_deploy']:,.0f} frames/s on Deploy-v2 against "
        f"{doc['ppo_fps_cartpole']:,.0f} on CartPole-v1. The first step of a fresh process "
        f"(kernels cached) {doc['first_step_s']:.2f} s.",
    ]
    frames = doc.get("render_frames_ms")
    if frames:
        each = ", ".join(f"{task} {ms:.1f} ms" for task, ms in frames.items())
        lines[-1] += f" An rgb_array frame (median): {each}."
    return "\n".join(lines) + f"\n\n{_provenance(doc)}"


REFERENCE_CASES = {
    "launch": "full launch, 200 m at 10 m/s to the drum, 300 s held",
    "retrieval": "full retrieval at 2 m/s, 20 % valved",
    "random": "random commands from 200 m",
}
"""The benchmark's reference cases (``scripts/benchmark.py``'s ``_reference_accuracy``)."""


def _benchmark_reference(doc: dict[str, Any]) -> str:
    """The default integration against DOP853 (rtol 1e-10) per case, and the evaluations of
    the equations per 10 s step by phase."""
    ref = doc["reference"]
    lines = [
        "| case | steps | peak winch tension | final altitude | worst 10 s tension sample "
        "| evaluations per step (DOP853's) | faster than DOP853 |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for key, label in REFERENCE_CASES.items():
        c = ref[key]
        lines.append(
            f"| {label} | {c['steps']} | {c['peak_tension_rel_err']:.1e} | "
            f"{c['final_altitude_rel_err']:.1e} | {c['worst_sample_rel_err']:.1e} | "
            f"{c['evaluations_per_step']:.1f} ({c['reference_evaluations_per_step']:.0f}) | "
            f"{c['speedup']:.0f}x |"
        )
    phases = ", ".join(f"{k} {v:.1f}" for k, v in ref["evaluations_per_step"].items())
    lines += ["", f"Evaluations per 10 s step by phase: {phases}."]
    return "\n".join(lines) + f"\n\n{_provenance(doc)}"


def _record(doc: dict[str, Any]) -> str:
    """A record of summaries kept from an earlier environment version whose episodes were not
    kept (``docs/results/five-seeds-v1.json``): its rows as reported, and its commands."""
    lines = [
        f"{doc['what']} ({doc['environment']}, {doc['date']}; P(> controller) against "
        f"`{doc['controller']}`):",
        "",
        "| task, wind | agent (config) | episodes | success | breaks | return IQM "
        "| time to goal (s) | P(> controller) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in doc["rows"]:
        ttg = "-" if r["time_to_goal_s"] is None else f"{r['time_to_goal_s']:.0f}"
        lines.append(
            f"| {r['task'].capitalize()} p{r['wind']} | {r['agent']} (`{r['config']}`) "
            f"| {r['episodes']} | {r['success']} | {r['breaks']} | {r['return_iqm']} | {ttg} "
            f"| {r['p_over_controller']} |"
        )
    commands = "\n".join(f"    {c}" for c in doc["commands"])
    return "\n".join(lines) + f"\n\nMade then with (`R` the training folders):\n\n{commands}"


TABLES: dict[str, tuple[str, Callable[[dict[str, Any]], str]]] = {
    "benchmark": ("benchmark", _benchmark),
    "benchmark-reference": ("benchmark", _benchmark_reference),
    "baselines-summary": ("baselines", _summary),
    "baselines-deploy": ("baselines", _evaluation("deploy")),
    "baselines-retrieve": ("baselines", _evaluation("retrieve")),
    "baselines-station": ("station", _evaluation("station")),
    "station-goal": ("station-goal", _evaluation("station")),
    "station-forecast": ("station-forecast", _evaluation("station")),
    "mission": ("mission", _evaluation("mission")),
    "outcome-convergence": ("outcome_convergence", _convergence),
    "ladder-deploy": ("ladder-deploy", _ladder("deploy")),
    "ladder-retrieve": ("ladder-retrieve", _ladder("retrieve")),
    "ladder-retrieve-full": ("ladder-retrieve-full", _ladder("retrieve")),
    "ladder-station": ("ladder-station", _ladder("station")),
    "five-seeds-deploy": ("five-seeds-deploy", _evaluation("deploy")),
    "five-seeds-retrieve": ("five-seeds-retrieve", _evaluation("retrieve")),
    "five-seeds-v1": ("five-seeds-v1", _record),
}
"""Block name -> (result file, its formatter)."""


def render(name: str) -> str:
    """The markdown of the README block ``name``."""
    source, fmt = TABLES[name]
    return fmt(load(source)) + "\n"


def rewrite(text: str) -> str:
    """``text`` with every marked block regenerated (an unknown block name is an error)."""

    def sub(m: re.Match) -> str:
        name = m.group("name")
        if name not in TABLES:
            raise KeyError(f"result block {name!r} has no table (known: {sorted(TABLES)})")
        return m.group(1) + render(name) + m.group(4)

    return BLOCK.sub(sub, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite every page's marked blocks")
    args = ap.parse_args(argv)
    if args.write:
        for page in pages():
            text = page.read_text(encoding="utf-8")
            new = rewrite(text)
            if new != text:
                page.write_text(new, encoding="utf-8")
                print(f"rewrote the result blocks of {page.relative_to(ROOT)}")
        return 0
    for name in TABLES:
        print(f"<!-- results:{name} -->\n{render(name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
