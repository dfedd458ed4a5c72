"""Markdown tables of an evaluation document: per agent and percentile, per training run, and
the comparison with the baseline."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any


def _pct(r: dict[str, Any]) -> str:
    return f"{r['rate']:.0%} [{100 * r['low']:.0f}, {100 * r['high']:.0f}]"


def _ci(d: dict[str, Any] | None, fmt: str, which: str = "mean") -> str:
    if d is None:
        return "-"
    v, lo, hi = d[which], d[f"{which}_low"], d[f"{which}_high"]
    return f"{fmt.format(v)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def _fmt(fmt: str, v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return fmt.format(v)


TABLE_HEAD = (
    "agent",
    "wind pct",
    "n",
    "success",
    "breaks",
    "return mean",
    "return IQM",
    "peak T/S (unbroken)",
    "peak T/S max (unbroken)",
    "peak q (Pa)",
    "time to goal (s)",
    "drift (km)",
    "helium used (%)",
)


def _row(name: str, p: str, s: dict[str, Any]) -> list[str]:
    iv = s["intervals"]
    if s["n_unbroken"] == 0:
        ts, ts_max = "all broken", "all broken"
    else:
        ts = _ci(iv["peak_tension_ratio"], "{:.3f}")
        ts_max = _fmt("{:.3f}", s["worst_peak_tension_ratio"])
    return [
        name,
        p,
        str(s["n_episodes"]),
        _pct(s["success"]),
        _pct(s["breaks"]),
        _ci(iv["return"], "{:.1f}"),
        _ci(iv["return"], "{:.1f}", "iqm"),
        ts,
        ts_max,
        _fmt("{:.0f}", s["mean_peak_dynamic_pressure_pa"]),
        _ci(iv["time_to_goal_s"], "{:.0f}"),
        _fmt("{:.1f}", s["mean_max_downrange_km"]),
        _ci(iv["helium_used_pct"], "{:.1f}"),
    ]


def table_rows(doc: dict[str, Any], overall: bool = True) -> list[list[str]]:
    """One row per agent and percentile (and one over all percentiles, ``overall``)."""
    rows = []
    for name, res in doc["agents"].items():
        for p, entry in res["percentiles"].items():
            rows.append(_row(name, p, entry["summary"]))
        if overall and len(res["percentiles"]) > 1 and "all" in res:
            rows.append(_row(name, "all", res["all"]["summary"]))
    return rows


def _markdown(head: Sequence[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def format_table(doc: dict[str, Any], overall: bool = True) -> str:
    """A markdown table: one row per agent and percentile, the 95 % intervals in brackets
    (Wilson for the rates, stratified bootstrap for the rest); peak T/S over the episodes that
    did not break; time to goal over the successful ones."""
    return _markdown(TABLE_HEAD, table_rows(doc, overall))


def format_runs_table(doc: dict[str, Any]) -> str | None:
    """Per training run of the agents with several (None if there are none)."""
    rows = []
    for name, res in doc["agents"].items():
        for label, run in (res.get("per_run") or {}).items():
            for p, entry in run["percentiles"].items():
                rows.append(_row(f"{name} {label}", p, entry["summary"]))
            if len(run["percentiles"]) > 1:
                rows.append(_row(f"{name} {label}", "all", run["all"]["summary"]))
    return _markdown(TABLE_HEAD, rows) if rows else None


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


def format_report(doc: dict[str, Any]) -> str:
    """The main table, the per-run table and the comparison, as markdown."""
    parts = [format_table(doc)]
    runs = format_runs_table(doc)
    if runs:
        parts.append("Per training run:\n\n" + runs)
    comp = format_comparison(doc)
    if comp:
        parts.append(comp)
    return "\n\n".join(parts)
