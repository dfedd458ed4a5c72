"""The normalized score against known cases: the references at 0 and 100, an agent halfway at
50, paired resampling (an agent a constant offset from a reference has a zero-width interval),
runs averaged per seed, strata pooled, and no score where the references do not differ."""

from __future__ import annotations

import numpy as np
import pytest

from agents.evaluation.scores import REFERENCES, normalized_scores


def _agent(returns_by_pct: dict[str, list[float]], runs: int = 1, offset_per_run=0.0):
    pcts = {}
    for p, rets in returns_by_pct.items():
        eps = []
        for r in range(runs):
            for s, ret in enumerate(rets):
                eps.append({"seed": s, "return": ret + r * offset_per_run, "run": f"seed {r}"})
        pcts[p] = {"episodes": eps}
    return {"percentiles": pcts}


def _doc(agents, task="deploy"):
    return {"task": task, "agents": agents}


RNG = np.random.default_rng(0)
RULE = list(RNG.uniform(40.0, 90.0, 40))
PLAN = [r + 10.0 + RNG.uniform(0.0, 4.0) for r in RULE]  # 10-14 above the rule, episode by episode


def test_the_references_score_0_and_100_and_the_midpoint_50():
    mid = [(a + b) / 2 for a, b in zip(RULE, PLAN, strict=True)]
    doc = _doc({"tension-limited-tuned": _agent({"95": RULE}), "mpc": _agent({"95": PLAN}),
                "half": _agent({"95": mid})})  # fmt: skip
    s = normalized_scores(doc)
    cell = s["percentiles"]["95"]
    assert (s["low"], s["high"]) == REFERENCES["deploy"]
    assert cell["measured"] and cell["headroom"]["low"] > 0
    ag = cell["agents"]
    assert ag["tension-limited-tuned"] == {"score": 0.0, "low": 0.0, "high": 0.0}
    assert ag["mpc"]["score"] == pytest.approx(100.0)
    assert ag["mpc"]["low"] == pytest.approx(100.0) and ag["mpc"]["high"] == pytest.approx(100.0)
    assert ag["half"]["score"] == pytest.approx(50.0)
    assert ag["half"]["low"] == pytest.approx(50.0) and ag["half"]["high"] == pytest.approx(50.0)


def test_an_agent_beyond_the_planner_scores_above_100_and_a_bad_one_below_0():
    better = [p + 5.0 for p in PLAN]
    worse = [r - 12.0 for r in RULE]
    doc = _doc({"tension-limited-tuned": _agent({"95": RULE}), "mpc": _agent({"95": PLAN}),
                "better": _agent({"95": better}), "worse": _agent({"95": worse})})  # fmt: skip
    ag = normalized_scores(doc)["percentiles"]["95"]["agents"]
    gap = np.mean(PLAN) - np.mean(RULE)
    assert ag["better"]["score"] == pytest.approx(100.0 * (1 + 5.0 / gap))
    assert ag["worse"]["score"] == pytest.approx(-100.0 * 12.0 / gap)
    assert ag["better"]["low"] > 100.0 and ag["worse"]["high"] < 0.0


def test_a_noisy_agent_gets_an_interval_around_its_score():
    noisy = [r + RNG.normal(6.0, 8.0) for r in RULE]
    doc = _doc({"tension-limited-tuned": _agent({"95": RULE}), "mpc": _agent({"95": PLAN}),
                "noisy": _agent({"95": noisy})})  # fmt: skip
    ag = normalized_scores(doc, reps=500)["percentiles"]["95"]["agents"]["noisy"]
    assert ag["low"] < ag["score"] < ag["high"] and ag["high"] - ag["low"] > 10.0


def test_runs_are_averaged_per_seed_and_strata_pooled():
    doc = _doc({
        "tension-limited-tuned": _agent({"90": RULE, "95": RULE}),
        "mpc": _agent({"90": PLAN, "95": PLAN}),
        # two runs, 4 below and 4 above the midpoint: their mean is the midpoint
        "two-runs": _agent({"90": [(a + b) / 2 - 4 for a, b in zip(RULE, PLAN, strict=True)],
                            "95": [(a + b) / 2 - 4 for a, b in zip(RULE, PLAN, strict=True)]},
                           runs=2, offset_per_run=8.0),
    })  # fmt: skip
    s = normalized_scores(doc)
    assert s["all"]["agents"]["two-runs"]["score"] == pytest.approx(50.0)
    assert s["percentiles"]["90"]["agents"]["two-runs"]["score"] == pytest.approx(50.0)


def test_no_headroom_no_score_and_missing_references_no_table():
    same = _doc({"tension-limited-tuned": _agent({"95": RULE}), "mpc": _agent({"95": RULE})})
    cell = normalized_scores(same)["percentiles"]["95"]
    assert not cell["measured"] and not cell["apart"]
    assert cell["agents"] == {"tension-limited-tuned": None, "mpc": None}
    assert normalized_scores(_doc({"mpc": _agent({"95": PLAN})})) is None
    assert normalized_scores(_doc({"a": _agent({"95": RULE})}, task="station")) is None


def test_unpaired_episodes_are_refused():
    doc = _doc({"tension-limited-tuned": _agent({"95": RULE}), "mpc": _agent({"95": PLAN[:10]})})
    with pytest.raises(ValueError, match="paired seeds"):
        normalized_scores(doc)


def test_the_evaluator_prints_and_writes_the_leaderboard(tmp_path, capsys):
    import gzip
    import json

    from agents.evaluation import main

    out = tmp_path / "ladder.json.gz"
    rc = main(["--agent", "tension-limited-tuned", "constant-15mps", "--task", "deploy",
               "--references", "tension-limited-tuned", "constant-15mps", "--suite", "tiny",
               "--percentiles", "75", "--max-episode-s", "2000", "--reps", "200", "--quiet",
               "--json", str(out)])  # fmt: skip
    assert rc == 0
    text = capsys.readouterr().out
    assert "Normalized score (0 = tension-limited-tuned, 100 = constant-15mps" in text
    with gzip.open(out, "rt") as fh:
        doc = json.load(fh)["tasks"]["deploy"]
    cell = doc["scores"]["percentiles"]["75"]
    assert set(cell["agents"]) == {"tension-limited-tuned", "constant-15mps"}
    assert "| constant-15mps |" in text.split("Normalized score")[1]


def test_a_reference_that_was_not_evaluated_is_one_line(capsys):
    from agents.evaluation import main

    with pytest.raises(SystemExit) as exc:
        main(["--agent", "tension-limited-tuned", "--task", "deploy", "--references",
              "tension-limited-tuned", "mcp", "--suite", "tiny", "--quiet"])  # fmt: skip
    assert exc.value.code == 2
    assert "--references: 'mcp' is not among the deploy agents" in capsys.readouterr().err
