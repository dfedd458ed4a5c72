"""The reward contract of Deploy and Retrieve (see the envs' docstrings, "Reward contract").

Each clause is checked on real episodes over wind percentiles 50-99, gusts on and off, with the
rule-based controllers (constant rates, tension-limited) and constant actions (doing nothing
among them):

(a) every successful episode returns more than every episode that breaks the cable or loses the
    balloon;
(b) doing nothing, and every constant action that does not succeed, scores below the best
    rule-based controller wherever that controller succeeds;
(c) every per-step term stays within its documented bound;
(d) progress is gamma Phi(s') - Phi(s) with Phi(terminal) = 0, so its discounted sum over a
    terminated episode is -Phi(s_0).

Retrievals start from 6 km of cable with a 40,000 s limit to keep them short; one test runs the
full 32.7 km retrievals at the default 150,000 s limit, where v0's penalties ranked breaking
above success.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

import agents
from tether_gym.tasks.base import RewardWeights
from tether_gym.tasks.runtime import TetherTask

PERCENTILES = (50.0, 75.0, 90.0, 95.0, 99.0)
RULE_BASED = ("tension-limited", "constant-slow", "constant-intermediate", "constant-fast")
# Constant actions [winch, vent]: doing nothing first, then pay-out / reel-in rates, venting.
CONSTANT = ((0.0, -1.0), (1.0, -1.0), (0.5, -1.0), (-1.0, -1.0), (-0.2, -1.0), (0.0, 1.0))
DO_NOTHING = "const(0, -1)"
SHORT_RETRIEVAL = {"initial_cable_length_m": 6000.0, "max_episode_s": 40_000.0}
TERMS = (
    "reward_progress",
    "reward_tension",
    "reward_dynamic_pressure",
    "reward_helium",
    "reward_break",
    "reward_ground",
    "reward_success",
    "reward_time",
    "reward_cable_on_ground",
)


@dataclass
class Episode:
    agent: str
    seed: int
    ret: float = 0.0
    discounted_progress: float = 0.0
    phi0: float = 0.0
    steps: int = 0
    success: bool = False
    failure: bool = False  # the cable broke or the balloon came down
    truncated: bool = False
    worst: dict = field(default_factory=dict)  # per term: (min, max) over the steps

    def __repr__(self) -> str:
        end = "success" if self.success else "failure" if self.failure else "other"
        return f"{self.agent}/seed {self.seed}: {end}, return {self.ret:.2f}, {self.steps} steps"


def _agents(task: str):
    out = [(name, agents.make_agent(name, task)) for name in RULE_BASED]
    out += [(f"const({w:g}, {v:g})", np.array([w, v], np.float32)) for w, v in CONSTANT]
    return out


def _phi(task: TetherTask, info: dict) -> np.ndarray:
    """The potential recomputed from the info (the documented formula)."""
    tc = task.config
    n = tc.max_steps
    scale = tc.reward_weights.progress / (1.0 + (1.0 - tc.gamma) * (n - 1))
    if tc.task == "deploy":
        goal = info["goal_altitude_m"]
        phi = 1.0 - np.abs(info["altitude_m"] - goal) / goal
    else:
        phi = 1.0 - info["cable_length_m"] / task.full_length
    return scale * np.clip(np.nan_to_num(phi, nan=0.0), 0.0, 1.0)


def run_group(task_name: str, percentile: float, gusts: bool, seeds, **options) -> list[Episode]:
    """The first episode of every (agent, seed), all stepped as one batch; checks (c) and (d)
    on every step."""
    roster = _agents(task_name)
    rows = [(name, policy, s) for name, policy in roster for s in seeds]
    task = TetherTask(len(rows), task=task_name, wind_percentile=percentile, gusts=gusts, **options)
    rngs = [np.random.default_rng(s) for _, _, s in rows]
    task.reset(np.arange(len(rows)), rngs, None)
    info0 = task.info_arrays(step=False)
    phi_prev = _phi(task, info0)
    eps = [Episode(name, s, phi0=float(phi_prev[i])) for i, (name, _, s) in enumerate(rows)]
    tc, w = task.config, task.config.reward_weights
    n = tc.max_steps
    gamma = tc.gamma
    c = w.progress / (1 + (1 - gamma) * (n - 1))
    bounds = {  # (c): the documented per-step bounds
        "reward_progress": (-c, c),
        "reward_tension": (-w.tension / n, 0.0),
        "reward_dynamic_pressure": (-w.dynamic_pressure / n, 0.0),
        "reward_helium": (-w.helium, 0.0),
        "reward_time": (-w.time / n, -w.time / n),
        "reward_cable_on_ground": (-w.cable_on_ground / n, 0.0),
        "reward_break": (-w.cable_break, 0.0),
        "reward_ground": (-w.cable_break, 0.0),
        "reward_success": (0.0, w.success),
    }
    live = np.ones(len(rows), dtype=bool)
    obs = task.observe()
    for _step in range(n):
        actions = np.zeros((len(rows), 2))
        for name, policy in roster:
            idx = [i for i, r in enumerate(rows) if r[0] == name]
            if isinstance(policy, np.ndarray):
                actions[idx] = policy
            else:
                actions[idx] = policy.act_batch(obs[idx])
        reward, term, trunc = task.step(actions, rngs)
        info = task.info_arrays()
        obs = task.observe()
        phi = np.where(term, 0.0, _phi(task, info))
        for i in np.flatnonzero(live):
            ep = eps[i]
            terms = {key: float(info[key][i]) for key in TERMS}
            assert reward[i] == pytest.approx(sum(terms.values()), abs=1e-9), (ep, terms)
            for key, v in terms.items():
                lo, hi = bounds[key]
                assert lo - 1e-12 <= v <= hi + 1e-12, f"(c) {key} = {v} outside {lo, hi}: {ep}"
            # (d) the progress term is gamma Phi(s') - Phi(s), Phi(terminal) = 0.
            want = gamma * phi[i] - phi_prev[i]
            assert terms["reward_progress"] == pytest.approx(want, rel=1e-9, abs=1e-12), ep
            ep.discounted_progress += gamma**ep.steps * terms["reward_progress"]
            ep.ret += float(reward[i])
            ep.steps += 1
            if term[i] or trunc[i]:
                ep.success = bool(info["is_success"][i])
                ep.failure = bool(info["broken"][i] or info["ground_contact"][i])
                ep.truncated = bool(trunc[i] and not term[i])
                if term[i]:  # the shaping telescopes: the discounted sum is -Phi(s_0)
                    assert ep.discounted_progress == pytest.approx(-ep.phi0, abs=1e-9), ep
        phi_prev = phi
        live &= ~(term | trunc)
        if not live.any():
            break
    assert not live.any(), "every episode ends by the time limit"
    return eps


def check_contract(eps: list[Episode], where: str) -> None:
    w = RewardWeights()
    successes = [e for e in eps if e.success]
    failures = [e for e in eps if e.failure]
    # (a), with the documented margins: a success returns >= success - budget, a failure
    # <= -cable_break, anything else lies in [-budget, progress].
    for e in successes:
        assert e.ret >= w.success - w.budget, f"{where}: {e}"
    for e in failures:
        assert e.ret <= -w.cable_break, f"{where}: {e}"
    for e in eps:
        if not (e.success or e.failure):
            assert -w.budget <= e.ret <= w.progress, f"{where}: {e}"
    if successes and failures:
        assert min(e.ret for e in successes) > max(e.ret for e in failures), where
    # (b) where a rule-based controller succeeds, doing nothing and every constant action that
    # does not succeed score below the best of them.
    rule = [e for e in successes if e.agent in RULE_BASED]
    if rule:
        best = max(e.ret for e in rule)
        for e in eps:
            if e.agent.startswith("const(") and (e.agent == DO_NOTHING or not e.success):
                assert e.ret < best, f"{where}: {e} scores above the best controller ({best})"


def _report(eps, where):
    print(where, sorted((e.agent, e.success, e.failure, round(e.ret, 2)) for e in eps))


@pytest.mark.parametrize("gusts", [False, True], ids=["steady", "gusts"])
def test_deploy_contract(gusts):
    seeds = (0, 1) if gusts else (0,)
    outcomes = {"success": 0, "failure": 0, "rule_success": 0}
    for pct in PERCENTILES:
        eps = run_group("deploy", pct, gusts, seeds)
        _report(eps, f"deploy p{pct:g}")
        check_contract(eps, f"deploy p{pct:g} gusts={gusts}")
        outcomes["success"] += sum(e.success for e in eps)
        outcomes["failure"] += sum(e.failure for e in eps)
        outcomes["rule_success"] += sum(e.success and e.agent in RULE_BASED for e in eps)
        if pct in (90.0, 95.0):  # the strong winds where v0's fixed band made success impossible
            assert any(e.success and e.agent == "tension-limited" for e in eps), pct
    assert all(outcomes.values()), f"the contract was not exercised: {outcomes}"


@pytest.mark.parametrize("gusts", [False, True], ids=["steady", "gusts"])
def test_retrieve_contract(gusts):
    seeds = (0, 1) if gusts else (0,)
    outcomes = {"success": 0, "failure": 0, "rule_success": 0}
    for pct in PERCENTILES:
        eps = run_group("retrieve", pct, gusts, seeds, **SHORT_RETRIEVAL)
        _report(eps, f"retrieve p{pct:g}")
        check_contract(eps, f"retrieve p{pct:g} gusts={gusts}")
        outcomes["success"] += sum(e.success for e in eps)
        outcomes["failure"] += sum(e.failure for e in eps)
        outcomes["rule_success"] += sum(e.success and e.agent in RULE_BASED for e in eps)
    assert all(outcomes.values()), f"the contract was not exercised: {outcomes}"


def test_full_retrieval_at_the_150000_s_limit():
    """From the whole cable in the 90-percentile wind (the v0 measurement): the paper's slow
    rate breaks, the tension-limited controller succeeds, doing nothing runs to 150,000 s;
    success ranks first, doing nothing second, the break last."""
    task = TetherTask(3, task="retrieve", wind_percentile=90.0)
    assert task.config.max_steps == 15_000
    roster = [agents.make_agent("constant-slow", "retrieve")]
    roster.append(agents.make_agent("tension-limited", "retrieve"))
    rngs = [np.random.default_rng(0) for _ in range(3)]
    task.reset(np.arange(3), rngs, None)
    obs = task.observe()
    ret = np.zeros(3)
    live = np.ones(3, dtype=bool)
    end = [None] * 3
    while live.any():
        actions = np.stack([roster[0].act(obs[0]), roster[1].act(obs[1]), [0.0, -1.0]])
        reward, term, trunc = task.step(actions, rngs)
        info = task.info_arrays()
        obs = task.observe()
        ret[live] += reward[live]
        for i in np.flatnonzero(live & (term | trunc)):
            if info["is_success"][i]:
                how = "success"
            elif info["broken"][i]:
                how = "broken"
            else:
                how = "truncated" if trunc[i] else "other"
            end[i] = (how, float(info["time_s"][i]))
        live &= ~(term | trunc)
    print(end, ret)
    assert end[1][0] == "success" and end[2] == ("truncated", 150_000.0), end
    if end[0][0] == "broken":
        assert ret[1] > ret[2] > ret[0], (end, ret)
    assert ret[1] > ret[2] and ret[1] > 0.0 > ret[2], (end, ret)
