"""scripts/evaluate.py and agents.evaluation: the tiny suite for every agent on both tasks (the
JSON is complete), the seed splits, intervals in the tables, agents with several training runs,
and the command line's errors.

The test runs pass ``--max-episode-s`` to keep them short (deployment 4,000 s, retrieval
3,000 s of simulated time instead of the defaults 20,000 s and 150,000 s); the benchmark's
numbers use the defaults.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import agents
from agents.base import make_layout
from agents.evaluation import (
    METRICS,
    SPLITS,
    evaluate,
    format_report,
    main,
    run_episodes,
    split_seeds,
    suite_seeds,
    summarise,
    train_env_seed,
)
from agents.policy import POLICY_DIR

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
                # null (strict JSON) only where no episode counts: no success, or all broken
                if v is None:
                    assert m == "mean_time_to_goal_s" or (
                        "tension" in m and summary["break_rate"] == 1.0
                    ), m
                else:
                    assert isinstance(v, (int, float)) and math.isfinite(v), m
            ret = summary["intervals"]["return"]
            assert ret["n"] == 2 and ret["mean_low"] <= ret["mean"] <= ret["mean_high"]
            assert (
                summary["success"]["low"] <= summary["success_rate"] <= summary["success"]["high"]
            )
        assert "all" in doc["agents"][name]
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == len(names) * (len(pcts) + 1)  # and one row over all percentiles
    episodes = list(csv.DictReader((tmp_path / f"{task}_episodes.csv").open()))
    assert len(episodes) == len(names) * len(pcts) * 2
    assert {int(e["seed"]) for e in episodes} == set(suite_seeds("tiny", 0))
    assert plot.stat().st_size > 10_000
    # P(agent > first agent) for every other agent, per percentile and over all
    comp = doc["comparisons"]
    assert comp["baseline"] == names[0] and set(comp["agents"]) == set(names[1:])
    for row in comp["agents"].values():
        assert set(row) == {*pcts, "all"}
        assert all(0.0 <= r["low"] <= r["poi"] <= r["high"] <= 1.0 for r in row.values())


def test_suites_are_nested_and_fixed():
    tiny, small, full = (suite_seeds(s, 0) for s in ("tiny", "small", "full"))
    assert (len(tiny), len(small), len(full)) == (2, 10, 100)
    assert full[:10] == small and small[:2] == tiny
    assert tiny == [2**30, 2**30 + 1]  # the documented test split, block 0
    assert not set(suite_seeds("full", 1)) & set(full)  # blocks are disjoint
    with pytest.raises(ValueError, match="suite"):
        suite_seeds("huge")
    with pytest.raises(ValueError, match="seed"):
        suite_seeds("tiny", -1)


def test_seed_splits_are_disjoint_ranges():
    lo_hi = sorted(SPLITS.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(lo_hi))
    assert lo_hi[0][0] == 0 and lo_hi[-1][1] <= 2**31 - 1
    for split, (lo, hi) in SPLITS.items():
        seeds = split_seeds(split, 50)
        assert seeds == list(range(lo, lo + 50)) and all(isinstance(s, int) for s in seeds)
        assert split_seeds(split, 5, start=7) == seeds[7:12]
        with pytest.raises(ValueError, match="past its end"):
            split_seeds(split, 2, start=hi - lo - 1)
    sets = [set(split_seeds(s, 1000)) for s in SPLITS]
    assert not (sets[0] & sets[1] or sets[0] & sets[2] or sets[1] & sets[2])
    # The training runs' env seeds lie in the train split, 10,000 apart (room for sub-envs).
    assert train_env_seed(0) == 0 and train_env_seed(4) == 40_000
    assert SPLITS["train"][0] <= train_env_seed(1000) < SPLITS["train"][1]
    with pytest.raises(ValueError, match="split"):
        split_seeds("dev", 3)
    for bad in (-1, 2.0, True):
        with pytest.raises(ValueError, match="n must"):
            split_seeds("train", bad)


def _episode(seed, ret, peak, broken=False, success=False, t=float("nan")):
    return {"seed": seed, "success": success, "broken": broken, "truncated": False,
            "return": ret, "steps": 10, "peak_tension_ratio": peak,
            "peak_dynamic_pressure_pa": 100.0, "time_to_goal_s": t, "max_downrange_km": 1.0,
            "final_altitude_km": 2.0, "final_cable_km": 3.0, "helium_used_pct": 0.0,
            "cost_steps": 0.0}  # fmt: skip


def test_summary_leaves_breaking_steps_out_of_the_tension_statistics():
    eps = [
        _episode(0, 90.0, 0.8, success=True, t=3000.0),
        _episode(1, 80.0, 0.6, success=True, t=5000.0),
        _episode(2, -100.0, 3.03, broken=True),
    ]
    s = summarise(eps)
    assert s["break_rate"] == pytest.approx(1 / 3) and s["breaks"]["k"] == 1
    assert s["worst_peak_tension_ratio"] == 0.8 and s["mean_peak_tension_ratio"] == 0.7
    assert s["intervals"]["peak_tension_ratio"]["n"] == 2 and s["n_unbroken"] == 2
    assert s["intervals"]["time_to_goal_s"]["mean"] == 4000.0
    assert s["intervals"]["return"]["n"] == 3
    broken = summarise([_episode(0, -100.0, 2.0, broken=True)])
    assert math.isnan(broken["worst_peak_tension_ratio"])
    assert broken["intervals"]["peak_tension_ratio"] is None
    doc = {"agents": {"a": {"percentiles": {"90": {"summary": broken}}}}}
    assert "all broken" in format_report(doc) and "2.000" not in format_report(doc)


def test_the_station_table_reports_time_on_station_not_success():
    """Station never succeeds (it lasts to the time limit): its table shows the time on station
    in hours where the other tasks show success and the time to goal; a record written before
    the key existed counts as unknown, not as zero."""
    eps = [{**_episode(i, 50.0, 0.5), "station_time_s": h * 3600.0} for i, h in enumerate((4, 5))]
    doc = {"task": "station", "agents": {"k": {"percentiles": {"90": {"summary": summarise(eps)}}}}}
    table = format_report(doc)
    head = table.splitlines()[0]
    assert "time on station (h)" in head and "success" not in head and "time to goal" not in head
    assert "| k | 90 | 2 | 4.50 [" in table, table
    deploy = format_report({**doc, "task": "deploy"}).splitlines()[0]
    assert "success" in deploy and "time on station" not in deploy
    assert summarise([_episode(0, 1.0, 0.5)])["intervals"]["station_time_s"] is None


def test_batched_episodes_equal_single_env_episodes():
    """Sub-env i of the batched evaluation plays the single env's episode with seeds[i]."""
    seeds = [5, 11]
    eps = run_episodes(
        lambda: agents.make_agent("tension-limited", "deploy"), "deploy", 90.0, seeds,
        {"gusts": True, "max_episode_s": 3000.0},
    )  # fmt: skip
    for seed, ep in zip(seeds, eps, strict=True):
        env = gym.make("tether_gym/Deploy-v2", wind_percentile=90, gusts=True, max_episode_s=3000.0)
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
    assert "| constant-fast | 75 | 2 | " in proc.stdout and "% [" in proc.stdout
    assert np.isfinite(json.loads(out.read_text())["tasks"]["deploy"]["agents"]["constant-fast"]
                       ["percentiles"]["75"]["summary"]["mean_return"])  # fmt: skip


def test_identical_agents_play_identical_paired_episodes():
    """Two copies of one agent on the suite: the same episodes, P(improvement) exactly 0.5."""
    doc = evaluate(["tension-limited", "tension-limited"], "deploy", [90.0], suite="tiny",
                   env_kwargs={"max_episode_s": 600.0}, reps=200)  # fmt: skip
    a, b = (res["percentiles"]["90"]["episodes"] for res in doc["agents"].values())
    assert [e["return"] for e in a] == [e["return"] for e in b]
    (row,) = doc["comparisons"]["agents"].values()
    assert row["90"]["poi"] == 0.5 and row["all"]["poi"] == 0.5


def _fake_runs(tmp_path, seeds):
    """Copies of the shipped ppo-deploy as training runs with the given seeds."""
    paths = []
    for s in seeds:
        run = tmp_path / f"ppo-deploy-s{s}"
        shutil.copytree(POLICY_DIR / "ppo-deploy", run)
        meta = json.loads((run / "agent.json").read_text())
        (run / "agent.json").write_text(json.dumps({**meta, "seed": s}))
        paths.append(str(run))
    return paths


def test_training_runs_are_one_agent_reported_across_and_per_seed(tmp_path):
    paths = _fake_runs(tmp_path, [0, 1])
    for agents_arg in ([str(tmp_path / "ppo-deploy-s*")], paths, [f"res={tmp_path}/ppo-*"]):
        out = tmp_path / "multi.json"
        rc = main(["--agent", "tension-limited", *agents_arg, "--task", "deploy",
                   "--percentiles", "90", "--suite", "tiny", "--max-episode-s", "600",
                   "--reps", "200", "--json", str(out), "--quiet"])  # fmt: skip
        assert rc == 0
        doc = json.loads(out.read_text())["tasks"]["deploy"]
        name = "res" if agents_arg[0].startswith("res=") else "ppo-deploy"
        assert list(doc["agents"]) == ["tension-limited", name]
        res = doc["agents"][name]
        assert [r["label"] for r in res["runs"]] == ["seed 0", "seed 1"]
        assert res["percentiles"]["90"]["summary"]["n_episodes"] == 4  # 2 runs x 2 episodes
        assert set(res["per_run"]) == {"seed 0", "seed 1"}
        per = res["per_run"]["seed 0"]["percentiles"]["90"]["summary"]
        assert per["n_episodes"] == 2
        assert {e["run"] for e in res["percentiles"]["90"]["episodes"]} == {"seed 0", "seed 1"}


def _cli_error(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert "error:" in err and "Traceback" not in err
    return err


def test_cli_errors_are_argparse_errors(capsys, tmp_path):
    base = ["--task", "deploy", "--suite", "tiny", "--max-episode-s", "600", "--quiet"]
    err = _cli_error(capsys, ["--agent", "no-such-agent", *base])
    assert "unknown agent 'no-such-agent'" in err and "tension-limited" in err
    err = _cli_error(capsys, ["--agent", "tension-limited", "--seed", "-1", *base])
    assert "--seed" in err and ">= 0" in err
    err = _cli_error(capsys, ["--agent", "tension-limited", "--percentiles", "120", *base])
    assert "[50, 99]" in err
    err = _cli_error(capsys, ["--agent", str(tmp_path / "nothing*"), *base])
    assert "matches no" in err
    err = _cli_error(capsys, ["--agent", "tension-limited", "--baseline", "x", *base])
    assert "--baseline" in err


def test_a_policy_for_another_task_is_an_error_or_skipped(capsys):
    args = ["--suite", "tiny", "--max-episode-s", "600", "--percentiles", "75", "--quiet"]
    err = _cli_error(capsys, ["--agent", "ppo-deploy", "--task", "retrieve", *args])
    assert "ppo-deploy" in err and "trained for 'deploy'" in err
    # With a task it fits too, the other is skipped and says so.
    assert main(["--agent", "ppo-deploy", "--task", "deploy", "retrieve", *args]) == 0
    out = capsys.readouterr()
    assert "retrieve: skipping ppo-deploy" in out.err and "retrieve: no agent" in out.err
    assert "| ppo-deploy | 75 |" in out.out and "Retrieve-v2" not in out.out


@given(
    st.lists(
        st.tuples(st.booleans(), st.booleans(), st.floats(-110, 100), st.floats(0.1, 3.5)),
        min_size=1,
        max_size=12,
    ),
    st.integers(1, 3),
)
@settings(max_examples=40, deadline=None)
def test_summaries_and_tables_hold_for_any_mix_of_outcomes(outcomes, n_strata):
    eps = [
        _episode(i, ret, peak, broken=brk, success=ok and not brk, t=1000.0 + i)
        for i, (ok, brk, ret, peak) in enumerate(outcomes)
    ]
    strata = [eps[k::n_strata] for k in range(n_strata) if eps[k::n_strata]]
    s = summarise(eps, strata, reps=100)
    assert s["n_episodes"] == len(eps) and s["n_unbroken"] == sum(not e["broken"] for e in eps)
    unbroken = [e["peak_tension_ratio"] for e in eps if not e["broken"]]
    if unbroken:
        assert s["worst_peak_tension_ratio"] == max(unbroken)
        iv = s["intervals"]["peak_tension_ratio"]
        # Inside the data's range up to the round-off of a mean (a mean of three equal values
        # can exceed them by one ulp).
        lo, hi = min(unbroken), max(unbroken)
        eps_ = 4 * np.finfo(float).eps * max(abs(lo), abs(hi), 1.0)
        assert lo - eps_ <= iv["mean_low"] <= iv["mean"] + eps_
        assert iv["mean"] <= iv["mean_high"] + eps_ and iv["mean_high"] <= hi + eps_
    else:
        assert s["intervals"]["peak_tension_ratio"] is None
    for rate in (s["success"], s["breaks"]):
        assert 0.0 <= rate["low"] <= rate["rate"] <= rate["high"] <= 1.0
    doc = {"agents": {"a": {"percentiles": {"90": {"summary": s}}, "all": {"summary": s}}}}
    table = format_report(doc)
    assert table.count("\n") == 2 and "nan" not in table


def test_the_planner_is_evaluated_by_name(capsys):
    """``--agent mpc`` (the README's command) reaches the planner, and the error for an unknown
    agent lists it (the planner is left out of list_agents() only because it is slow)."""
    args = ["--task", "deploy", "--suite", "tiny", "--percentiles", "90", "--quiet"]
    assert main(["--agent", "mpc", "tension-limited", "--max-episode-s", "60", *args]) == 0
    out = capsys.readouterr().out
    assert "| mpc | 90 | 2 |" in out and "| tension-limited | 90 | 2 |" in out
    err = _cli_error(capsys, ["--agent", "no-such-agent", "--max-episode-s", "60", *args])
    assert "'mpc'" in err


def test_chosen_episodes_replay_those_of_the_suite(capsys, tmp_path):
    """``--episodes`` plays the given test-split seeds: the same episodes, bit for bit, as in
    the suite they come from; seeds outside the test split are refused by name."""
    args = ["--agent", "tension-limited", "--task", "deploy", "--percentiles", "90", "--quiet"]
    short = ["--max-episode-s", "300"]
    suite = tmp_path / "suite.json"
    assert main([*args, *short, "--suite", "tiny", "--json", str(suite)]) == 0
    doc = json.loads(suite.read_text())["tasks"]["deploy"]
    eps = doc["agents"]["tension-limited"]["percentiles"]["90"]["episodes"]
    second = eps[1]["seed"]
    chosen = tmp_path / "chosen.json"
    assert main([*args, *short, "--episodes", str(second), "--json", str(chosen)]) == 0
    assert "1 chosen paired test episodes" in capsys.readouterr().out
    doc2 = json.loads(chosen.read_text())["tasks"]["deploy"]
    assert doc2["suite"] == "episodes" and doc2["seeds"] == [second]
    (ep,) = doc2["agents"]["tension-limited"]["percentiles"]["90"]["episodes"]
    assert ep == eps[1]
    err = _cli_error(capsys, [*args, *short, "--episodes", "5"])
    assert "--episodes" in err and "test-split seed" in err
    err = _cli_error(capsys, [*args, *short, "--episodes", str(second), str(second)])
    assert "distinct" in err


def test_the_station_keeper_is_evaluated_by_name(capsys):
    """``--agent tension-feedback --task station`` (the Station-v2 baseline) is an agent of the
    evaluator, listed for that task only."""
    assert "tension-feedback" in agents.list_agents("station")
    assert "tension-feedback" not in agents.list_agents("deploy")
    args = ["--task", "station", "--suite", "tiny", "--percentiles", "75", "--quiet"]
    assert main(["--agent", "tension-feedback", "random", "--max-episode-s", "600", *args]) == 0
    assert "| tension-feedback | 75 | 2 |" in capsys.readouterr().out


def test_a_running_evaluation_reports_its_progress(monkeypatch):
    """No silent wait: every PROGRESS_EVERY_S seconds a line with the step and the episodes
    done (here every step, the interval set to 0)."""
    from agents.evaluation import runner

    monkeypatch.setattr(runner, "PROGRESS_EVERY_S", 0.0)
    lines: list[str] = []
    evaluate(["constant-fast"], "deploy", [75.0], suite="tiny",
             env_kwargs={"max_episode_s": 100.0}, reps=100, log=lines.append)  # fmt: skip
    progress = [line for line in lines if "episodes done" in line]
    assert progress and "constant-fast p75: step " in progress[0], lines
    assert "/10, " in progress[0]  # 100 s at 10 s steps: the limit is shown


def test_the_goal_offset_reaches_every_agent_of_an_evaluation():
    """``--env-kwarg observe_goal=true``: every agent is built on the observation with the goal
    offset (the rules read their components by name, so they play the same episodes), and a
    policy built for another layout is refused with the option named."""
    kwargs = {"max_episode_s": 300.0}
    with_goal = evaluate(["tension-feedback", "random"], "station", [75.0], suite="tiny",
                         env_kwargs={**kwargs, "observe_goal": True}, reps=100)  # fmt: skip
    plain = evaluate(["tension-feedback", "random"], "station", [75.0], suite="tiny",
                     env_kwargs=kwargs, reps=100)  # fmt: skip
    for name in ("tension-feedback", "random"):
        a, b = (d["agents"][name]["percentiles"]["75"]["episodes"] for d in (with_goal, plain))
        assert [e["return"] for e in a] == [e["return"] for e in b], name
    agent = agents.make_agent("tension-feedback", "station", observe_goal=True)
    assert agent.layout == make_layout(observe_goal=True)


def test_a_policy_reads_its_components_from_a_larger_observation(tmp_path):
    """A policy trained without the goal offset acts in an environment with it as without it
    (the extra is left out); one trained with it is refused where the environment lacks it."""
    plain = agents.make_agent("ppo-station", "station")
    wider = agents.make_agent("ppo-station", "station", observe_goal=True)
    e1 = gym.make("tether_gym/Station-v2", max_episode_s=300.0)
    e2 = gym.make("tether_gym/Station-v2", max_episode_s=300.0, observe_goal=True)
    o1, _ = e1.reset(seed=5)
    o2, _ = e2.reset(seed=5)
    for _ in range(5):
        a1, a2 = plain.act(o1), wider.act(o2)
        np.testing.assert_array_equal(a1, a2)
        o1, *_ = e1.step(a1)
        o2, *_ = e2.step(a2)
    with pytest.raises(ValueError, match="n_links=3"):
        agents.make_agent("ppo-station", "station", n_links=4)
    run = tmp_path / "goal-policy"
    shutil.copytree(POLICY_DIR / "ppo-station", run)
    meta = json.loads((run / "agent.json").read_text())
    meta["env_kwargs"] = {**meta["env_kwargs"], "observe_goal": True}
    (run / "agent.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="observe_goal=true"):
        agents.make_agent(str(run), "station")


def test_a_policy_trained_with_the_goal_offset_is_evaluated_by_name(tmp_path):
    """The suite is played with the observation options a policy needs (they do not change the
    episodes), recorded in the document; the rules and the other policies leave them out."""
    run = tmp_path / "goal-policy"
    shutil.copytree(POLICY_DIR / "ppo-station", run)
    meta = json.loads((run / "agent.json").read_text())
    meta["env_kwargs"] = {**meta["env_kwargs"], "observe_goal": True}
    meta["drop_observations"] = ["time_left", "goal_offset"]  # the same network: it reads 22
    (run / "agent.json").write_text(json.dumps(meta))
    doc = evaluate(["tension-feedback", "ppo-station", str(run)], "station", [75.0],
                   suite="tiny", env_kwargs={"max_episode_s": 200.0}, reps=100)  # fmt: skip
    assert doc["env_kwargs"]["observe_goal"] is True
    eps = [res["percentiles"]["75"]["episodes"] for res in doc["agents"].values()]
    assert [e["return"] for e in eps[1]] == [e["return"] for e in eps[2]]  # same network


def test_a_policy_trained_with_a_forecast_is_evaluated_by_name_and_refused_without(tmp_path):
    """A policy's forecast leads come from its agent.json: the suite is played with them (the
    episodes are the same: a policy that drops them plays as the one without them), and a
    layout without them is refused, naming the option."""
    run = tmp_path / "forecast-policy"
    shutil.copytree(POLICY_DIR / "ppo-station", run)
    meta = json.loads((run / "agent.json").read_text())
    meta["env_kwargs"] = {**meta["env_kwargs"], "observe_forecast_h": [1.0]}
    meta["drop_observations"] = ["time_left", "forecast_1h"]  # the same network: it reads 22
    (run / "agent.json").write_text(json.dumps(meta))
    doc = evaluate(["ppo-station", str(run)], "station", [75.0], suite="tiny",
                   env_kwargs={"max_episode_s": 200.0}, reps=100)  # fmt: skip
    assert tuple(doc["env_kwargs"]["observe_forecast_h"]) == (1.0,)
    eps = [res["percentiles"]["75"]["episodes"] for res in doc["agents"].values()]
    assert [e["return"] for e in eps[0]] == [e["return"] for e in eps[1]]
    with pytest.raises(ValueError, match="observe_forecast_h"):
        agents.make_agent(str(run), "station")
    assert agents.make_agent(str(run), "station", observe_forecast_h=(1.0, 6.0)).layout == (
        make_layout(observe_forecast_h=(1.0, 6.0))
    )
