"""Seed splits and suites: the disjoint train / validation / test ranges of episode seeds, and
the fixed paired test suites (prefixes of one block of the test split; see the package docs)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.base import check_task

SPLITS = {"train": (0, 2**29), "validation": (2**29, 2**30), "test": (2**30, 2**31 - 1)}
TRAIN_SEED_BLOCK = 10_000  # train-split seeds per training seed (sub-environments s*1e4 + i)
SUITE_BLOCK = 1_000  # test-split seeds per suite block (--seed)
SUITES = {"tiny": 2, "small": 10, "full": 100}
DEFAULT_PERCENTILES = {
    "deploy": (75.0, 90.0, 95.0),
    "retrieve": (75.0, 90.0),
    "station": (75.0, 90.0),
    "mission": (75.0, 90.0),
}
FALLBACK_PERCENTILES = (75.0, 90.0, 95.0)  # a task not listed above (e.g. a new one)
VALIDATION_EPISODES = 8  # per percentile, the training callback's default


def default_percentiles(task: str) -> tuple[float, ...]:
    """The wind percentiles a task is evaluated at by default."""
    return DEFAULT_PERCENTILES.get(check_task(task), FALLBACK_PERCENTILES)


def split_seeds(split: str, n: int, start: int = 0) -> list[int]:
    """The first ``n`` episode seeds of ``split`` (``"train"``, ``"validation"``, ``"test"``),
    after skipping ``start``; the three splits are disjoint integer ranges (module docstring)."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {tuple(SPLITS)}, got {split!r}")
    for name, v in (("n", n), ("start", start)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
    lo, hi = SPLITS[split]
    if lo + start + n > hi:
        raise ValueError(
            f"split {split!r} holds {hi - lo} seeds; start={start} + n={n} runs past its end"
        )
    return list(range(lo + int(start), lo + int(start) + int(n)))


def train_env_seed(training_seed: int) -> int:
    """The seed of a training run's vector environment (sub-environment i: this + i), in the
    train split: ``training_seed * 10,000`` (seed 0 keeps the shipped policies' env seed)."""
    if not isinstance(training_seed, (int, np.integer)) or training_seed < 0:
        raise ValueError(f"training_seed must be an integer >= 0, got {training_seed!r}")
    return split_seeds("train", 1, start=int(training_seed) * TRAIN_SEED_BLOCK)[0]


def validation_seeds(n: int = VALIDATION_EPISODES) -> list[int]:
    """The checkpoint-selection seeds (the same at every percentile)."""
    return split_seeds("validation", n)


def suite_seeds(suite: str, seed: int = 0) -> list[int]:
    """The suite's test-split seeds in block ``seed``; tiny ⊂ small ⊂ full (each a prefix)."""
    if suite not in SUITES:
        raise ValueError(f"suite must be one of {tuple(SUITES)}, got {suite!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0 (a block of the test split), got {seed!r}")
    return split_seeds("test", SUITES[suite], start=int(seed) * SUITE_BLOCK)


def chosen_episodes(seeds: Sequence[int]) -> list[int]:
    """``seeds`` as a list, checked to be distinct seeds of the test split."""
    lo, hi = SPLITS["test"]
    out = []
    for s in seeds:
        if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or not lo <= s < hi:
            raise ValueError(f"episodes: a test-split seed in [{lo}, {hi}) expected, got {s!r}")
        out.append(int(s))
    if not out or len(set(out)) < len(out):
        raise ValueError(f"episodes: distinct test-split seeds expected, got {list(seeds)!r}")
    return out
