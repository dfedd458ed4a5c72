"""The Ray sweep on an embedded local Ray with two CPUs: a trial killed after its first
checkpoint is retried from it, and every trial's results are gathered (needs ray[tune]; CI runs
it in the RLlib environment)."""

from __future__ import annotations

import csv
import json

import pytest

pytestmark = pytest.mark.clients
ray = pytest.importorskip("ray")


def test_tiny_sweep_retries_a_killed_trial_and_loses_nothing(tmp_path):
    from agents.sweep import SweepConfig, run

    marks = tmp_path / "marks"
    marks.mkdir()
    cfg = SweepConfig(
        algos=("ppo",),
        seeds=(0, 1),
        tasks=("deploy",),
        percentiles=(75.0, 90.0),
        timesteps=128,
        chunk=64,
        num_envs=2,
        eval_episodes=1,
        env_options={"max_episode_s": 200.0},
        out=str(tmp_path / "sweep"),
        num_cpus=2,
        max_failures=1,
        fail_once_dir=str(marks),
    )
    try:
        rows = run(cfg)
    finally:
        ray.shutdown()
    # Both trials were killed once (after their first 64-step checkpoint) and finished.
    assert sorted(p.name for p in marks.iterdir()) == ["ppo-deploy-0", "ppo-deploy-1"]
    assert len(rows) == 2 * 2, rows
    assert all(r["timesteps"] == 128 for r in rows), rows
    assert all(r["restored_from"] == 64 for r in rows), rows  # resumed, not restarted
    doc = json.loads((tmp_path / "sweep" / "results.json").read_text())
    assert doc["failed_trials"] == [] and len(doc["rows"]) == 4
    with open(tmp_path / "sweep" / "results.csv", encoding="utf-8") as fh:
        assert len(list(csv.DictReader(fh))) == 4
    assert (tmp_path / "sweep" / "results.png").stat().st_size > 0
    winds = {r["wind"] for r in rows}
    assert winds == {"summer_i p75.0", "summer_i p90.0"}
