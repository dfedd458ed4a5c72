"""The comparison plot: points with 95 % interval bars, one panel row per task."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


# Panels: (title, how to get (value, low, high) from a summary).
def _rate(key: str):
    return lambda s: (s[key]["rate"], s[key]["low"], s[key]["high"])


def _interval(name: str, which: str = "mean"):
    def get(s):
        d = s["intervals"][name]
        if d is None:
            return (math.nan, math.nan, math.nan)
        return (d[which], d[f"{which}_low"], d[f"{which}_high"])

    return get


PLOT_PANELS = (
    ("success rate (Wilson 95 %)", _rate("success")),
    ("cable-break rate (Wilson 95 %)", _rate("breaks")),
    ("peak tension / strength, unbroken episodes (mean, 95 %)", _interval("peak_tension_ratio")),
    ("peak dynamic pressure, Pa (mean, 95 %)", _interval("peak_dynamic_pressure_pa")),
    ("helium vented, % of start (mean, 95 %)", _interval("helium_used_pct")),
    ("return (IQM, 95 %)", _interval("return", "iqm")),
)


def plot(docs: Sequence[dict[str, Any]], path: Path) -> None:
    """Points with 95 % interval bars (agents side by side within each wind percentile), one
    panel row per task. The tension panel leaves out broken episodes (the break-rate panel
    counts them; a cell where every episode broke is an x at the bottom) and its axis spans
    the intervals, so no breaking step's ratio squashes it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nrow, ncol = len(docs), len(PLOT_PANELS)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 3.0 * nrow + 0.8), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for r, doc in enumerate(docs):
        names = list(doc["agents"])
        pcts = [f"{p:g}" for p in doc["percentiles"]]
        width = 0.8 / max(len(names), 1)
        for c, (label, get) in enumerate(PLOT_PANELS):
            ax = axes[r][c]
            lows, highs = [], []
            for k, name in enumerate(names):
                vals = np.array(
                    [get(doc["agents"][name]["percentiles"][p]["summary"]) for p in pcts]
                )
                x = np.arange(len(pcts)) + (k - (len(names) - 1) / 2) * width
                v, lo, hi = vals.T
                ok = np.isfinite(v)
                ax.errorbar(
                    x[ok],
                    v[ok],
                    yerr=[v[ok] - lo[ok], hi[ok] - v[ok]],
                    fmt="o",
                    ms=3.5,
                    capsize=2,
                    lw=1,
                    color=cmap(k % 10),
                    label=name,
                )
                for xb in x[~ok]:  # no episode counts (all broken, or none succeeded)
                    ax.text(
                        xb,
                        0.03,
                        "x",
                        transform=ax.get_xaxis_transform(),
                        ha="center",
                        color=cmap(k % 10),
                        fontsize=8,
                    )
                lows += list(lo[ok])
                highs += list(hi[ok])
            if c == 2:
                if lows:
                    lo_, hi_ = min(lows), max(max(highs), 1.0)
                    pad = 0.05 * (hi_ - lo_ or 1.0)
                    ax.set_ylim(lo_ - pad, hi_ + pad)
                ax.axhline(1.0, color="k", lw=0.8, ls="--")
            if c in (0, 1):
                ax.set_ylim(-0.05, 1.05)
            if c == 5:
                ax.axhline(0.0, color="k", lw=0.6)
            ax.set_xticks(np.arange(len(pcts)), [f"p{p}" for p in pcts])
            ax.set_title(f"{doc['task']}: {label}", fontsize=8)
            ax.tick_params(labelsize=8)
        axes[r][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    suites = ", ".join(sorted({f"{d['suite']} suite, seed {d['seed']}" for d in docs}))
    settings = "".join(sorted({d.get("setting", "") for d in docs}))
    fig.suptitle(
        f"tether_gym baseline agents ({suites}{settings}; Summer I winds with gusts; 95 % "
        "intervals)",
        fontsize=10,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
