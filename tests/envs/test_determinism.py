"""Seeding: the same seed gives the same episode bit for bit (observations, rewards, flags and
every info entry), with and without gusts and with a per-episode wind percentile."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

DEPLOY = "tether_gym/Deploy-v2"
RETRIEVE = "tether_gym/Retrieve-v2"
# Long enough for a few dozen steps without truncation; 5 km of cable keeps steps cheap.
DET = {"max_episode_s": 1000.0, "initial_cable_length_m": 5000.0}
N_STEPS = 30


def rollout(env, seed, actions, options=None):
    """(reset obs, reset info, [(obs, reward, terminated, truncated, info)]) of one episode."""
    obs, info = env.reset(seed=seed, options=options)
    steps = []
    for a in actions:
        out = env.step(a)
        steps.append(out)
        if out[2] or out[3]:
            break
    return obs, info, steps


def assert_same_rollout(a, b, assert_obs_equal, assert_info_equal, label):
    assert_obs_equal(a[0], b[0], f"{label} reset")
    assert_info_equal(a[1], b[1], f"{label} reset")
    assert len(a[2]) == len(b[2]), f"{label}: {len(a[2])} vs {len(b[2])} steps"
    for k, (sa, sb) in enumerate(zip(a[2], b[2], strict=True)):
        assert_obs_equal(sa[0], sb[0], f"{label} step {k}")
        assert sa[1:4] == sb[1:4], f"{label} step {k}: (r, te, tr) {sa[1:4]} vs {sb[1:4]}"
        assert_info_equal(sa[4], sb[4], f"{label} step {k}")


def random_actions(rng, n=N_STEPS):
    return [rng.uniform(-1.0, 1.0, 2).astype(np.float32) for _ in range(n)]


CASES = {
    "plain": {},
    "gusts": {"gusts": True},
    "percentiles": {"wind_percentile": (75, 90, 95), "observe_wind_percentile": True},
    "gusts+range": {"gusts": True, "wind_percentile_range": (60.0, 95.0)},
}


@pytest.mark.parametrize(
    ("env_id", "case"),
    [(DEPLOY, case) for case in CASES] + [(RETRIEVE, "gusts"), (RETRIEVE, "percentiles")],
)
def test_same_seed_same_episode(env_id, case, action_rng, assert_obs_equal, assert_info_equal):
    options = {**DET, **CASES[case]}
    actions = random_actions(action_rng)
    env_a = gym.make(env_id, **options)
    env_b = gym.make(env_id, **options)
    first = rollout(env_a, 11, actions)
    second = rollout(env_b, 11, actions)
    assert len(first[2]) == N_STEPS, f"episode ended after {len(first[2])} steps"
    assert_same_rollout(first, second, assert_obs_equal, assert_info_equal, f"{case} two envs")
    # The same env reseeded after an episode replays it too (no state leaks across resets).
    again = rollout(env_a, 11, actions)
    assert_same_rollout(first, again, assert_obs_equal, assert_info_equal, f"{case} reseeded")


def test_gusts_depend_on_the_seed(action_rng):
    """With gusts the seed matters (so the determinism test above can tell seeds apart)."""
    actions = random_actions(action_rng, 10)
    env = gym.make(DEPLOY, gusts=True, **DET)
    a = rollout(env, 1, actions)
    b = rollout(env, 2, actions)
    assert np.array_equal(a[0], b[0]), "the start (equilibrium in the mean wind) is seed-free"
    differ = [k for k in range(10) if not np.array_equal(a[2][k][0], b[2][k][0])]
    assert differ, "seeds 1 and 2 gave identical gusty episodes"
    # Without gusts and with a fixed percentile the seed plays no role.
    plain = gym.make(DEPLOY, **DET)
    c, d = rollout(plain, 1, actions), rollout(plain, 2, actions)
    for k in range(10):
        np.testing.assert_array_equal(c[2][k][0], d[2][k][0], err_msg=f"step {k}")


def test_unseeded_reset_continues_the_generator(assert_obs_equal, assert_info_equal):
    """reset(seed=s) then reset() twice gives the same sequence in two envs."""
    options = {**DET, "wind_percentile": (75, 90, 95), "gusts": True}
    env_a, env_b = gym.make(DEPLOY, **options), gym.make(DEPLOY, **options)
    seq_a = [env_a.reset(seed=4)[1]["wind_percentile"]] + [
        env_a.reset()[1]["wind_percentile"] for _ in range(12)
    ]
    seq_b = [env_b.reset(seed=4)[1]["wind_percentile"]] + [
        env_b.reset()[1]["wind_percentile"] for _ in range(12)
    ]
    assert seq_a == seq_b, f"{seq_a} vs {seq_b}"
    assert len(set(seq_a)) > 1, f"unseeded resets drew one percentile only: {seq_a}"


def test_percentile_is_drawn_per_episode_from_the_seed():
    env = gym.make(DEPLOY, wind_percentile=(75, 90, 95), observe_wind_percentile=True, **DET)
    drawn = {}
    for seed in range(16):
        obs, info = env.reset(seed=seed)
        p = info["wind_percentile"]
        assert p in (75.0, 90.0, 95.0), f"seed {seed}: percentile {p}"
        assert obs[-1] == pytest.approx((p - 50.0) / 49.0), f"seed {seed}: observed {obs[-1]}"
        again = env.reset(seed=seed)[1]["wind_percentile"]
        assert again == p, f"seed {seed}: {p} then {again}"
        drawn[seed] = p
    assert len(set(drawn.values())) >= 2, f"16 seeds all drew the same percentile: {drawn}"
    # Different percentiles mean different winds, hence different starting states.
    s75 = next(s for s, p in drawn.items() if p == 75.0)
    other = next(s for s, p in drawn.items() if p != 75.0)
    o75, i75 = env.reset(seed=s75)
    o_other, i_other = env.reset(seed=other)
    assert i75["downrange_m"] != i_other["downrange_m"], (
        f"percentiles 75 and {drawn[other]} gave the same start"
    )
    assert not np.array_equal(o75, o_other)


def test_percentile_range_draw_in_range():
    env = gym.make(DEPLOY, wind_percentile_range=(60.0, 95.0), **DET)
    drawn = [env.reset(seed=s)[1]["wind_percentile"] for s in range(8)]
    assert all(60.0 <= p <= 95.0 for p in drawn), drawn
    assert all(round(p, 1) == p for p in drawn), f"not in 0.1 steps: {drawn}"
    assert len(set(drawn)) >= 4, f"8 seeds drew only {sorted(set(drawn))}"


def test_reset_option_overrides_the_draw():
    env = gym.make(DEPLOY, wind_percentile=(75, 90, 95), **DET)
    for seed in range(4):
        _, info = env.reset(seed=seed, options={"wind_percentile": 62.5})
        assert info["wind_percentile"] == 62.5, f"seed {seed}: {info['wind_percentile']}"
