"""Markdown tables of an evaluation document: per agent and percentile, per training run, and
the comparison with the baseline."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any


def _pct(r: dict[str, Any]) -> str:
    return f"{r['rate']:.0%} [{100 * r['low']:.0f}, {100 * r['high']:.0f}]"


def _ci(d: dict[str, Any] | None, fmt: str, which: str = "mean", scale: float = 1.0) -> str:
    if d is None:
        return "-"
    v, lo, hi = (scale * d[k] for k in (which, f"{which}_low", f"{which}_high"))
    return f"{fmt.format(v)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def _fmt(fmt: str, v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return fmt.format(v)


def _peak_ts(s: dict[str, Any]) -> tuple[str, str]:
    if s["n_unbroken"] == 0:
        return "all broken", "all broken"
    return (
        _ci(s["intervals"]["peak_tension_ratio"], "{:.3f}"),
        _fmt("{:.3f}", s["worst_peak_tension_ratio"]),
    )


# A table's columns: (heading, cell of a row's summary). The station task has no success (it
# lasts to the time limit), so its table shows the time on station in place of the success
# and the time to goal.
Column = tuple[str, Callable[[dict[str, Any]], str]]
_SUCCESS: Column = ("success", lambda s: _pct(s["success"]))
_TIME_TO_GOAL: Column = (
    "time to goal (s)",
    lambda s: _ci(s["intervals"]["time_to_goal_s"], "{:.0f}"),
)
_ON_STATION: Column = (
    "time on station (h)",
    lambda s: _ci(s["intervals"].get("station_time_s"), "{:.2f}", scale=1 / 3600),
)
_SCIENCE: Column = (
    "science time (h)",
    lambda s: _ci(s["intervals"].get("station_time_s"), "{:.2f}", scale=1 / 3600),
)
_COMMON_HEAD: tuple[Column, ...] = (
    ("breaks", lambda s: _pct(s["breaks"])),
    ("return mean", lambda s: _ci(s["intervals"]["return"], "{:.1f}")),
    ("return IQM", lambda s: _ci(s["intervals"]["return"], "{:.1f}", "iqm")),
    ("peak T/S (unbroken)", lambda s: _peak_ts(s)[0]),
    ("peak T/S max (unbroken)", lambda s: _peak_ts(s)[1]),
    ("peak q (Pa)", lambda s: _fmt("{:.0f}", s["mean_peak_dynamic_pressure_pa"])),
)
_COMMON_TAIL: tuple[Column, ...] = (
    ("drift (km)", lambda s: _fmt("{:.1f}", s["mean_max_downrange_km"])),
    ("helium used (%)", lambda s: _ci(s["intervals"]["helium_used_pct"], "{:.1f}")),
)


def columns(task: str | None) -> tuple[Column, ...]:
    """The columns of ``task``'s table after agent, wind percentile and episode count."""
    if task == "station":
        return (_ON_STATION, *_COMMON_HEAD, *_COMMON_TAIL)
    if task == "mission":
        return (_SUCCESS, _SCIENCE, *_COMMON_HEAD, *_COMMON_TAIL)
    return (_SUCCESS, *_COMMON_HEAD, _TIME_TO_GOAL, *_COMMON_TAIL)


def table_head(task: str | None) -> tuple[str, ...]:
    """The headings of ``task``'s table."""
    return ("agent", "wind pct", "n", *(h for h, _ in columns(task)))


TABLE_HEAD = table_head("deploy")
"""The headings of a deployment or retrieval table (:func:`table_head` gives any task's)."""


def _row(name: str, p: str, s: dict[str, Any], task: str | None = None) -> list[str]:
    return [name, p, str(s["n_episodes"]), *(cell(s) for _, cell in columns(task))]


def table_rows(doc: dict[str, Any], overall: bool = True) -> list[list[str]]:
    """One row per agent and percentile (and one over all percentiles, ``overall``)."""
    rows = []
    for name, res in doc["agents"].items():
        for p, entry in res["percentiles"].items():
            rows.append(_row(name, p, entry["summary"], doc.get("task")))
        if overall and len(res["percentiles"]) > 1 and "all" in res:
            rows.append(_row(name, "all", res["all"]["summary"], doc.get("task")))
    return rows


def _markdown(head: Sequence[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def format_table(doc: dict[str, Any], overall: bool = True) -> str:
    """A markdown table: one row per agent and percentile, the 95 % intervals in brackets
    (Wilson for the rates, stratified bootstrap for the rest); peak T/S over the episodes that
    did not break; time to goal over the successful ones."""
    return _markdown(table_head(doc.get("task")), table_rows(doc, overall))


def format_runs_table(doc: dict[str, Any]) -> str | None:
    """Per training run of the agents with several (None if there are none)."""
    rows = []
    for name, res in doc["agents"].items():
        for label, run in (res.get("per_run") or {}).items():
            for p, entry in run["percentiles"].items():
                rows.append(_row(f"{name} {label}", p, entry["summary"], doc.get("task")))
            if len(run["percentiles"]) > 1:
                rows.append(_row(f"{name} {label}", "all", run["all"]["summary"], doc.get("task")))
    return _markdown(table_head(doc.get("task")), rows) if rows else None


def format_comparison(doc: dict[str, Any]) -> str | None:
    """P(agent > baseline) on the return per percentile and over all, with 95 % intervals."""
    comp = doc.get("comparisons")
    if not comp:
        return None
    pcts = list(next(iter(comp["agents"].values())))
    head = ["agent", *[f"p{p}" if p != "all" else "all" for p in pcts]]
    rows = [
        [name, *[f"{r[p]['poi']:.2f} [{r[p]['low']:.2f}, {r[p]['high']:.2f}]" for p in pcts]]
        for name, r in comp["agents"].items()
    ]
    title = f"P({comp['metric']} of agent > {comp['metric']} of {comp['baseline']}):"
    return title + "\n\n" + _markdown(head, rows)


def _score(d: dict[str, Any] | None) -> str:
    if d is None:
        return "no headroom"
    return f"{d['score']:.0f} [{d['low']:.0f}, {d['high']:.0f}]"


def format_scores(doc: dict[str, Any]) -> str | None:
    """The leaderboard: every agent's normalized score (0 = the best rule, 100 = the
    clairvoyant planner; mean return, paired bootstrap intervals) per wind percentile and
    over all, best first, under the headroom each cell measured; None without the scores."""
    sc = doc.get("scores")
    if not sc:
        return None
    cells = {**sc["percentiles"], **({"all": sc["all"]} if "all" in sc else {})}
    order = "all" if "all" in cells else next(iter(cells))
    names = list(cells[order]["agents"])

    def key(name: str) -> float:
        d = cells[order]["agents"][name]
        return -d["score"] if d is not None else 0.0

    head = ["agent", *[f"p{p}" if p != "all" else "all" for p in cells]]
    rows = [[n, *[_score(c["agents"][n]) for c in cells.values()]] for n in sorted(names, key=key)]
    room = "; ".join(
        f"{'p' + p if p != 'all' else 'all'} {c['headroom']['mean']:.1f} "
        f"[{c['headroom']['low']:.1f}, {c['headroom']['high']:.1f}]"
        + ("" if c["apart"] else " (the references' own intervals overlap)")
        for p, c in cells.items()
    )
    title = (
        f"Normalized score (0 = {sc['low']}, 100 = {sc['high']}, on the {sc['metric']}; 95 % "
        f"paired stratified-bootstrap intervals). Headroom, {sc['high']} - {sc['low']}: {room}."
    )
    return title + "\n\n" + _markdown(head, rows)


def format_report(doc: dict[str, Any]) -> str:
    """The leaderboard (where the references were evaluated), the main table, the per-run
    table and the comparison, as markdown."""
    scores = format_scores(doc)
    parts = ([scores] if scores else []) + [format_table(doc)]
    runs = format_runs_table(doc)
    if runs:
        parts.append("Per training run:\n\n" + runs)
    comp = format_comparison(doc)
    if comp:
        parts.append(comp)
    return "\n\n".join(parts)
