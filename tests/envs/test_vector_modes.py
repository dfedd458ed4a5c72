"""The native vector env against Gymnasium's SyncVectorEnv over single envs, in each autoreset
mode: same seeds and actions give equal observations, rewards, flags and infos (with their
``_key`` masks, and ``final_obs``/``final_info`` in same-step mode). Also its ``call`` /
``get_attr`` / ``set_attr`` and the mode's configuration.

Gymnasium batches a single env's ``np.bool_`` info values into object arrays (its
``_add_info`` treats only Python scalars and ``np.number`` as numbers) with None where a
sub-env reports nothing; the native env gives bool arrays (False there). The comparison reads
such keys where their masks are set.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

DEPLOY = "tether_gym/Deploy-v2"
N = 3
# Episodes of 10 steps, all ending together (in next-step mode the following step autoresets
# every sub-env at once, so the step-only keys are absent from the info); gusts and a
# per-episode percentile make each sub-env's random stream matter.
VEC = {
    "max_episode_s": 100.0,
    "initial_cable_length_m": 5000.0,
    "gusts": True,
    "wind_percentile": (75, 90, 95),
}
# station_window_s=0: success at the first step on station and settled (v0's rule; v1's
# default judges it over 300 s).
STAGGER = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0, "station_window_s": 0.0}
ON_STATION = {"initial_cable_length_m": 32_000.0}  # on station and settled: succeeds at once
MODES = list(AutoresetMode)


def make_pair(mode, options, render_mode=None):
    native = gym.make_vec(
        DEPLOY,
        num_envs=N,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        render_mode=render_mode,
        **options,
    )
    sync = gym.make_vec(
        DEPLOY,
        num_envs=N,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        render_mode=render_mode,
        **options,
    )
    assert isinstance(sync, SyncVectorEnv)
    return native, sync


def check_native_dtypes(info, where):
    for key, value in info.items():
        if key == "final_info":
            check_native_dtypes(value, f"{where}[final_info]")
        elif key == "final_obs":
            assert value.dtype == object, where
        else:
            assert isinstance(value, np.ndarray), f"{where}: {key} is {type(value)}"
            expected = (np.bool_,) if key.startswith("_") else (np.float64, np.bool_)
            assert value.dtype.type in expected, f"{where}: {key} has dtype {value.dtype}"
            assert value.shape[0] == N, f"{where}: {key} has shape {value.shape}"


def assert_same_info(a, b, where):
    """Native info ``a`` equals SyncVectorEnv's ``b`` (keys, masks, values)."""
    assert set(a) == set(b), f"{where}: keys differ: {sorted(set(a) ^ set(b))}"
    for key in a:
        if key.startswith("_"):
            assert a[key].dtype == np.bool_ and np.array_equal(a[key], b[key]), (
                f"{where}: mask {key} {a[key]} vs {b[key]}"
            )
            continue
        if key == "final_info":
            assert_same_info(a[key], b[key], f"{where}[final_info]")
            continue
        mask = a["_" + key]
        va, vb = a[key], b[key]
        if vb.dtype != object:
            assert va.dtype == vb.dtype, f"{where}: {key} dtype {va.dtype} vs {vb.dtype}"
            assert np.array_equal(va, vb), f"{where}: {key} = {va} vs {vb}"
            continue
        for i in range(N):
            if not mask[i]:
                continue
            x, y = np.asarray(va[i]), np.asarray(vb[i])
            assert x.dtype == y.dtype and x.shape == y.shape, f"{where}: {key}[{i}] {x!r} {y!r}"
            assert np.array_equal(x, y), f"{where}: {key}[{i}] = {x} vs {y}"


def assert_same_step(a, b, where):
    names = ("obs", "reward", "terminated", "truncated")
    for name, x, y in zip(names, a[:4], b[:4], strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where}: {name} {x.dtype} {y.dtype}"
        assert np.array_equal(x, y), f"{where}: {name} {x} vs {y}"
    check_native_dtypes(a[4], where)
    assert_same_info(a[4], b[4], where)


def reset_both(native, sync, options, where):
    a, b = native.reset(options=dict(options)), sync.reset(options=dict(options))
    assert np.array_equal(a[0], b[0]), f"{where}: observations differ"
    check_native_dtypes(a[1], where)
    assert_same_info(a[1], b[1], where)


def run_pair(native, sync, rng, steps, seed, hook=None):
    """Step both with the same random actions (``hook(t, native, sync, actions)`` may reset
    before step t and change the actions); in disabled mode, reset what ended (the user's
    job). Returns the numbers of terminations, truncations and steps with a final_info."""
    out_n, out_s = native.reset(seed=seed), sync.reset(seed=seed)
    assert_same_info(out_n[1], out_s[1], "reset")
    assert np.array_equal(out_n[0], out_s[0])
    counts = np.zeros(3, dtype=int)
    ended = np.zeros(N, dtype=bool)
    for t in range(steps):
        if native.autoreset_mode == AutoresetMode.DISABLED and ended.any():
            reset_both(native, sync, {"reset_mask": ended}, f"reset of the ended before {t}")
        actions = rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32)
        if hook is not None:
            actions = hook(t, native, sync, actions)
        a, b = native.step(actions), sync.step(actions)
        assert_same_step(a, b, f"step {t}")
        ended = a[2] | a[3]
        counts += (int(a[2].sum()), int(a[3].sum()), int("final_info" in a[4]))
    return counts


@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
def test_matches_sync_vector_env_across_episode_ends(mode, action_rng):
    native, sync = make_pair(mode, VEC)
    assert native.autoreset_mode == mode and native.metadata["autoreset_mode"] == mode
    _terminated, truncated, finals = run_pair(native, sync, action_rng, 25, 100)
    assert truncated == 2 * N, f"{truncated} truncations in 25 steps of 10-step episodes"
    assert finals == (2 if mode == AutoresetMode.SAME_STEP else 0), finals
    native.close()
    sync.close()


@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
def test_matches_sync_vector_env_with_staggered_ends(mode, action_rng):
    """Sub-env 1 is reset on station (a partial reset) and succeeds at its next step while the
    others are mid-episode; later the others truncate while it is mid-episode."""
    native, sync = make_pair(mode, STAGGER)

    def hook(t, nat, syn, actions):
        if t == 3:
            options = {"reset_mask": np.array([False, True, False]), **ON_STATION}
            reset_both(nat, syn, options, "partial reset")
        if t in (3, 4):
            actions[1] = [0.0, -1.0]  # hold the winch: sub-env 1 is settled on station
        return actions

    terminated, truncated, finals = run_pair(native, sync, action_rng, 16, 5, hook)
    assert terminated >= 1, "sub-env 1 did not succeed after its partial reset"
    assert truncated >= 2, f"{truncated} truncations"
    if mode == AutoresetMode.SAME_STEP:
        assert finals >= 2, finals
    native.close()
    sync.close()


def test_same_step_final_obs_and_info():
    native = gym.make_vec(
        DEPLOY,
        num_envs=N,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        max_episode_s=20.0,
        initial_cable_length_m=5000.0,
    )
    single = gym.make(DEPLOY, max_episode_s=20.0, initial_cable_length_m=5000.0)
    native.reset(seed=1)
    single.reset(seed=1)
    actions = np.zeros((N, 2), np.float32)
    native.step(actions)
    single.step(actions[0])
    obs, _rew, _te, truncated, info = native.step(actions)
    last, *_rest, last_info = single.step(actions[0])
    assert truncated.all()
    assert info["_final_obs"].all() and info["final_obs"].dtype == object
    np.testing.assert_array_equal(info["final_obs"][0], last)
    assert info["final_info"]["time_s"][0] == last_info["time_s"] == 20.0
    reset_obs, _ = single.reset()
    np.testing.assert_array_equal(obs[0], reset_obs)  # the returned obs is the reset obs
    native.close()


def test_disabled_mode_refuses_a_step_before_the_reset():
    native = gym.make_vec(
        DEPLOY,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
        max_episode_s=10.0,
    )
    native.reset(seed=0)
    _o, _r, _te, truncated, _i = native.step(np.zeros((2, 2), np.float32))
    assert truncated.all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        native.step(np.zeros((2, 2), np.float32))
    native.reset(options={"reset_mask": np.array([True, True])})
    native.step(np.zeros((2, 2), np.float32))
    native.close()


def test_autoreset_mode_values_and_errors():
    from tether_gym.envs import DeployVectorEnv

    for mode in AutoresetMode:
        for value in (mode, mode.value):
            env = DeployVectorEnv(2, autoreset_mode=value)
            assert env.autoreset_mode is mode and env.metadata["autoreset_mode"] is mode
    assert DeployVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP  # class default
    with pytest.raises(ValueError, match="autoreset_mode"):
        DeployVectorEnv(2, autoreset_mode="same_step")
    with pytest.raises(ValueError, match="render_mode"):
        DeployVectorEnv(2, render_mode="human")
    with pytest.raises(ValueError, match="shape"):
        DeployVectorEnv(2).reset(options={"reset_mask": np.array([True])})


def test_call_get_attr_set_attr_as_sync_vector_env():
    native, sync = make_pair(AutoresetMode.NEXT_STEP, STAGGER, render_mode="rgb_array")
    native.reset(seed=4)
    sync.reset(seed=4)
    for name in ("render_mode", "observation_space", "action_space", "np_random_seed"):
        a, b = native.get_attr(name), sync.get_attr(name)
        assert isinstance(a, tuple) and a == b, (name, a, b)
    states = [g.bit_generator.state for g in native.get_attr("np_random")]
    assert states == [g.bit_generator.state for g in sync.get_attr("np_random")]
    frames_n, frames_s = native.call("render"), sync.call("render")
    assert len(frames_n) == N
    for fa, fb in zip(frames_n, frames_s, strict=True):
        np.testing.assert_array_equal(fa, fb)
    assert native.call("get_wrapper_attr", "render_mode") == ("rgb_array",) * N
    # Per sub-env generators can be replaced; both then play the same episodes.
    gens = [np.random.default_rng(10 + i) for i in range(N)]
    native.set_attr("np_random", gens)
    sync.set_attr("np_random", [np.random.default_rng(10 + i) for i in range(N)])
    assert native.get_attr("np_random") == tuple(gens)
    a, b = native.reset(), sync.reset()
    np.testing.assert_array_equal(a[0], b[0])
    # Shared attributes take one value; methods of the batched env are not per sub-env.
    native.set_attr("render_fps_note", 1)
    assert native.get_attr("render_fps_note") == (1,) * N
    with pytest.raises(ValueError, match="shared"):
        native.set_attr("render_fps_note", [1, 2, 3])
    with pytest.raises(ValueError, match="length"):
        native.set_attr("np_random", gens[:2])
    with pytest.raises(AttributeError):
        native.get_attr("no_such_attribute")
    with pytest.raises(AttributeError, match="batched"):
        native.call("reset")
    native.close()
    sync.close()
