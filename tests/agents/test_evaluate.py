"""scripts/evaluate.py: the tiny suite for every agent on both tasks; the JSON is complete.

The test runs pass ``--max-episode-s`` to keep them short (deployment 4,000 s, retrieval
3,000 s of simulated time instead of the defaults 20,000 s and 150,000 s); the benchmark's
numbers use the defaults.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.evaluation import METRICS, main, run_episodes, suite_seeds

ROOT = Path(__file__).resolve().parents[2]
SHORT = {"deploy": "4000", "retrieve": "3000"}


@pytest.mark.parametrize("task", ["deploy", "retrieve"])
def test_tiny_suite_for_every_agent(tmp_path, task):
    names = agents.list_agents(task)
    assert len(names) >= 5
    out = tmp_path / f"{task}.json"
    csv_path = tmp_path / f"{task}.csv"
    plot = tmp_path / f"{task}.png"
    rc = main(
        ["--agent", *names, "--task", task, "--suite", "tiny", "--seed", "0",
         "--max-episode-s", SHORT[task], "--json", str(out), "--csv", str(csv_path),
         "--plot", str(plot), "--quiet"]
    )  # fmt: skip
    assert rc == 0
    doc = json.loads(out.read_text())["tasks"][task]
    pcts = {"deploy": ["75", "90", "95"], "retrieve": ["75", "90"]}[task]
    assert doc["seeds"] == suite_seeds("tiny", 0)
    assert set(doc["agents"]) == set(names)
    for name in names:
        per = doc["agents"][name]["percentiles"]
        assert sorted(per) == sorted(pcts)
        for p in pcts:
            summary = per[p]["summary"]
            assert set(METRICS) <= set(summary), set(METRICS) - set(summary)
            assert summary["n_episodes"] == 2 and len(per[p]["episodes"]) == 2
            for m in METRICS:
                v = summary[m]
                assert isinstance(v, (int, float))
                assert math.isfinite(v) or m == "mean_time_to_goal_s"
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == len(names) * len(pcts)
    assert plot.stat().st_size > 10_000


def test_suites_are_nested_and_fixed():
    tiny, small, full = (suite_seeds(s, 0) for s in ("tiny", "small", "full"))
    assert (len(tiny), len(small), len(full)) == (2, 10, 50)
    assert full[:10] == small and small[:2] == tiny
    assert suite_seeds("small", 1) != small
    with pytest.raises(ValueError, match="suite"):
        suite_seeds("huge")


def test_batched_episodes_equal_single_env_episodes():
    """Sub-env i of the batched evaluation plays the single env's episode with seeds[i]."""
    seeds = [5, 11]
    eps = run_episodes(
        lambda: agents.make_agent("tension-limited", "deploy"), "deploy", 90.0, seeds,
        {"gusts": True, "max_episode_s": 3000.0},
    )  # fmt: skip
    for seed, ep in zip(seeds, eps, strict=True):
        env = gym.make("tether_gym/Deploy-v1", wind_percentile=90, gusts=True, max_episode_s=3000.0)
        agent = agents.make_agent("tension-limited", "deploy")
        obs, _ = env.reset(seed=seed)
        total, peak, steps = 0.0, 0.0, 0
        while True:
            obs, r, terminated, truncated, info = env.step(agent.act(obs))
            total += r
            steps += 1
            peak = max(peak, info["tension_ratio_peak"])
            if terminated or truncated:
                break
        assert ep["seed"] == seed and ep["steps"] == steps
        assert ep["return"] == pytest.approx(total, rel=1e-9, abs=1e-9)
        assert ep["peak_tension_ratio"] >= peak - 1e-12
        assert ep["broken"] == info["broken"] and ep["success"] == info["is_success"]


def test_random_agent_episodes_are_reproducible():
    def run():
        return run_episodes(
            lambda: agents.make_agent("random", "deploy"), "deploy", 75.0, [1, 2],
            {"max_episode_s": 600.0},
        )  # fmt: skip

    a, b = run(), run()
    assert [e["return"] for e in a] == [e["return"] for e in b]
    assert a[0]["return"] != a[1]["return"]


def test_script_runs_from_the_command_line(tmp_path):
    out = tmp_path / "e.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "evaluate.py"), "--agent", "constant-fast",
         "--task", "deploy", "--percentiles", "75", "--suite", "tiny", "--max-episode-s", "600",
         "--json", str(out), "--quiet"],
        capture_output=True, text=True, timeout=120, cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "| constant-fast | 75 |" in proc.stdout
    assert np.isfinite(json.loads(out.read_text())["tasks"]["deploy"]["agents"]["constant-fast"]
                       ["percentiles"]["75"]["summary"]["mean_return"])  # fmt: skip
