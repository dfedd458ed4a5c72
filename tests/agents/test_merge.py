"""Evaluations made apart and merged equal the evaluation made at once (same episodes, same
summaries), restricted to the percentiles asked for; parts that played other episodes are
refused."""

from __future__ import annotations

import gzip
import json

import pytest

from agents.evaluation import evaluate
from agents.evaluation.merge import main, merge

KW = {"max_episode_s": 1500.0}
AGENTS = ["tension-limited-tuned", "constant-15mps"]


def _eval(agents, pcts=(75, 90), suite="tiny"):
    return evaluate(agents, "deploy", list(pcts), suite, 0, KW, reps=200)


def test_merged_parts_equal_one_evaluation():
    joint = _eval(AGENTS)
    merged = merge([_eval(AGENTS[:1]), _eval(AGENTS[1:])], reps=200)
    assert list(merged["agents"]) == AGENTS
    for name in AGENTS:
        for p in ("75", "90"):
            a, b = merged["agents"][name]["percentiles"][p], joint["agents"][name]["percentiles"][p]
            assert json.dumps(a["episodes"]) == json.dumps(b["episodes"])  # NaN alike
        assert json.dumps(merged["agents"][name]["all"]["summary"]) == json.dumps(
            joint["agents"][name]["all"]["summary"]
        )
    assert merged["comparisons"]["agents"] == joint["comparisons"]["agents"]
    one = merge([joint], percentiles=[90], reps=200)
    assert one["percentiles"] == [90.0] and list(one["agents"][AGENTS[0]]["percentiles"]) == ["90"]
    assert (
        one["agents"][AGENTS[0]]["all"]["summary"]["mean_return"]
        == (joint["agents"][AGENTS[0]]["percentiles"]["90"]["summary"]["mean_return"])
    )


def test_parts_of_other_episodes_are_refused(tmp_path):
    with pytest.raises(ValueError, match="'seeds'"):
        merge([_eval(AGENTS[:1], pcts=(90,)), _eval(AGENTS[1:], pcts=(90,), suite="small")])
    part = tmp_path / "a.json.gz"
    with gzip.open(part, "wt") as fh:
        json.dump({"tasks": {"deploy": _eval(AGENTS, pcts=(90,))}}, fh)
    out = tmp_path / "m.json.gz"
    assert main([str(part), "--task", "deploy", "--json", str(out)]) == 0
    with gzip.open(out, "rt") as fh:
        doc = json.load(fh)
    assert (
        doc["tasks"]["deploy"]["merged_from"] == [""]
        and "agents.evaluation.merge" in (doc["command"])
    )
    with pytest.raises(SystemExit):
        main([str(part), "--task", "retrieve", "--json", str(out)])


def test_a_rung_added_to_a_merged_ladder_keeps_every_part_command():
    """Merging a merged ladder with one more part lists the commands of all the parts it was
    made from, not the earlier merge's own command."""
    a, b, c = (_eval([name], pcts=(90,)) for name in (*AGENTS, "constant-10mps"))
    a["command"], b["command"], c["command"] = "eval a", "eval b", "eval c"
    ladder = merge([a, b], reps=200)
    ladder["command"] = "merge a b"
    more = merge([ladder, c], reps=200)
    assert more["merged_from"] == ["eval a", "eval b", "eval c"]
    assert list(more["agents"]) == [*AGENTS, "constant-10mps"]


def test_an_agent_observing_more_is_merged_with_its_options_and_other_episodes_are_not():
    """Observation options do not change the episode: a part evaluated with the goal observed
    merges with one without, the agent's options recorded with its results and the rule's
    returns, played in both, checked equal; a part of another time limit is refused, and so
    is an agent whose returns differ between parts."""
    plain = _eval(AGENTS[:1], pcts=(90,))
    seen = evaluate(AGENTS, "deploy", [90], "tiny", 0, {**KW, "observe_goal": True}, reps=200)
    merged = merge([plain, seen], reps=200)
    assert merged["env_kwargs"] == plain["env_kwargs"] and "observe_goal" not in plain["env_kwargs"]
    assert "observation" not in merged["agents"][AGENTS[0]]  # kept from the first part
    assert merged["agents"][AGENTS[1]]["observation"] == {"observe_goal": True}
    longer = evaluate(AGENTS[:1], "deploy", [90], "tiny", 0, {"max_episode_s": 1600.0}, reps=200)
    with pytest.raises(ValueError, match="env_kwargs"):
        merge([plain, longer], reps=200)
    forged = json.loads(json.dumps(seen))
    forged["agents"][AGENTS[0]]["percentiles"]["90"]["episodes"][0]["return"] += 1.0
    with pytest.raises(ValueError, match="returns differently"):
        merge([plain, forged], reps=200)


def test_an_agent_evaluated_at_two_percentiles_apart_is_pooled():
    """The p75 and p90 runs of the same agents, merged, equal their joint evaluation."""
    joint = _eval(AGENTS)
    merged = merge([_eval(AGENTS, pcts=(90,)), _eval(AGENTS, pcts=(75,))], reps=200)
    assert merged["percentiles"] == [75.0, 90.0]
    for name in AGENTS:
        for p in ("75", "90"):
            a, b = merged["agents"][name]["percentiles"][p], joint["agents"][name]["percentiles"][p]
            assert json.dumps(a["episodes"]) == json.dumps(b["episodes"])
        assert json.dumps(merged["agents"][name]["all"]["summary"]) == json.dumps(
            joint["agents"][name]["all"]["summary"]
        )
    with pytest.raises(ValueError, match="no episodes at percentile"):
        merge([_eval(AGENTS, pcts=(90,)), _eval(AGENTS[:1], pcts=(75,))], [75, 90], reps=200)
