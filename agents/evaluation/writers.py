"""An evaluation's files: the document as strict JSON, the summaries and episodes as CSV."""

from __future__ import annotations

import csv
import gzip
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.episodes import EPISODE_KEYS
from agents.evaluation.summary import INTERVAL_METRICS, METRICS


def _clean(o):
    """JSON-ready: NaN and inf as null (strict JSON), numpy scalars as Python ones."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple, np.ndarray)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.integer, np.bool_)):
        return o.item()
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o


def write_json(doc: dict[str, Any], path: Path) -> None:
    """The document as strict JSON (NaN as null); a path ending in ``.gz`` gets it compact and
    gzipped with reproducible bytes (the committed results under ``docs/results/``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gz":
        data = json.dumps(_clean(doc), separators=(",", ":"), default=str, allow_nan=False)
        with gzip.GzipFile(path, "wb", mtime=0) as fh:
            fh.write(data.encode())
        return
    path.write_text(json.dumps(_clean(doc), indent=1, default=str, allow_nan=False) + "\n")


SUMMARY_CSV_EXTRA = (
    "success_low",
    "success_high",
    "break_low",
    "break_high",
    *[
        f"{m[0]}_{k}"
        for m in INTERVAL_METRICS
        for k in ("mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high", "n")
    ],
)


def _summary_csv_row(s: dict[str, Any]) -> list[Any]:
    row = [s[m] for m in METRICS]
    row += [s["success"]["low"], s["success"]["high"], s["breaks"]["low"], s["breaks"]["high"]]
    for name, _, _ in INTERVAL_METRICS:
        d = s["intervals"].get(name)
        keys = ("mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high", "n")
        row += [(d[k] if d else "") for k in keys]
    return row


def write_csv(docs: Sequence[dict[str, Any]], path: Path) -> Path:
    """The summaries (one row per task, agent, run and percentile, ``all`` included) at
    ``path``, and every episode at ``<path stem>_episodes.csv`` beside it; returns the latter."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "agent", "run", "wind_percentile", *METRICS, *SUMMARY_CSV_EXTRA])
        for doc in docs:
            for name, res in doc["agents"].items():
                groups = [("all runs", res), *(res.get("per_run") or {}).items()]
                for label, g in groups:
                    for p, entry in g["percentiles"].items():
                        w.writerow(
                            [doc["task"], name, label, p, *_summary_csv_row(entry["summary"])]
                        )
                    if "all" in g:
                        w.writerow(
                            [
                                doc["task"],
                                name,
                                label,
                                "all",
                                *_summary_csv_row(g["all"]["summary"]),
                            ]
                        )
    episodes = path.with_name(f"{path.stem}_episodes.csv")
    with episodes.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "agent", "run", "wind_percentile", *EPISODE_KEYS])
        for doc in docs:
            for name, res in doc["agents"].items():
                for p, entry in res["percentiles"].items():
                    for e in entry["episodes"]:
                        w.writerow(
                            [
                                doc["task"],
                                name,
                                e.get("run", ""),
                                p,
                                *[e.get(k, "") for k in EPISODE_KEYS],
                            ]
                        )
    return episodes
