"""The batched faces against single environments: the native Gymnasium VectorEnv (next-step
autoreset) and the stable-baselines3 VecEnv adapter (same-step autoreset).

Sub-environment i after ``reset(seed=s)`` (or ``vec.seed(s)``) must play exactly the episodes of
a single env reset with ``seed = s + i`` and then reset without a seed after each episode.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv

from tether_gym.envs import make_sb3_vec_env

DEPLOY = "tether_gym/Deploy-v2"
N_ENVS = 3
# Episodes of 10 steps; gusts and a per-episode percentile make every sub-environment's random
# stream matter (an extra or missing draw shows up in the next episode's wind).
VEC = {
    "max_episode_s": 100.0,
    "initial_cable_length_m": 5000.0,
    "gusts": True,
    "wind_percentile": (75, 90, 95),
    "observe_wind_percentile": True,
}
# Without gusts: a balloon started on station settles at once (the success used to stagger).
# station_window_s=0: success at the first step on station and settled (v0's rule; v1's
# default judges it over 300 s).
STAGGER = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0, "station_window_s": 0.0}
ON_STATION = {"initial_cable_length_m": 32_000.0}


def make_singles(options, n=N_ENVS):
    return [gym.make(DEPLOY, **options) for _ in range(n)]


def per_env_actions(rng, n=N_ENVS):
    return rng.uniform(-1.0, 1.0, (n, 2)).astype(np.float32)


# --------------------------------------------------------------------------- native VectorEnv


def check_native_step(vec_out, singles, done, actions, check_obs, check_info, t):
    """Advance the single envs by one step and compare them with one vector step."""
    v_obs, v_rew, v_te, v_tr, v_info = vec_out
    n_autoreset = 0
    for i, env in enumerate(singles):
        where = f"step {t} env {i}"
        if done[i]:
            # Next-step autoreset: the reset observation, reward 0, not done.
            obs, info = env.reset()
            assert (v_rew[i], v_te[i], v_tr[i]) == (0.0, False, False), (
                f"{where} (autoreset): reward/terminated/truncated "
                f"{(v_rew[i], v_te[i], v_tr[i])}, expected (0.0, False, False)"
            )
            for key in set(v_info) - set(info):
                if not key.startswith("_"):
                    assert np.all(v_info[key][i] == 0), f"{where}: {key} = {v_info[key][i]}"
            n_autoreset += 1
            done[i] = False
        else:
            obs, rew, te, tr, info = env.step(actions[i])
            assert v_rew[i] == rew, f"{where}: reward {v_rew[i]!r} vs single {rew!r}"
            assert (v_te[i], v_tr[i]) == (te, tr), f"{where}: {(v_te[i], v_tr[i])} vs {(te, tr)}"
            assert set(v_info) == set(info) | {"_" + k for k in info}, (
                f"{where}: vector info keys {sorted(set(v_info) ^ set(info))}"
            )
            done[i] = te or tr
        check_obs(v_obs[i], obs, where)
        check_info({k: v_info[k][i] for k in info}, info, where)
        for key in info:
            assert v_info["_" + key][i], f"{where}: mask _{key} is False"
    return n_autoreset


def test_native_vector_spaces_and_metadata():
    vec = gym.make_vec(DEPLOY, num_envs=N_ENVS, vectorization_mode="vector_entry_point", **VEC)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.num_envs == N_ENVS
    assert vec.single_observation_space.shape == (24,)
    assert vec.observation_space.shape == (N_ENVS, 24)
    assert vec.action_space.shape == (N_ENVS, 2)
    obs, info = vec.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (N_ENVS, 24), (obs.dtype, obs.shape)
    assert vec.observation_space.contains(obs)
    assert all(info[k].shape[0] == N_ENVS for k in info), "info entries are per sub-env"
    with pytest.raises(ValueError, match=r"\(2,\)"):
        vec.step(np.zeros((N_ENVS, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(2,\)"):
        vec.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="finite"):
        vec.step(np.full((N_ENVS, 2), np.nan, np.float32))
    vec.close()


def test_native_vector_matches_single_envs_across_autoresets(
    action_rng, assert_obs_equal, assert_info_equal
):
    seed = 100
    vec = gym.make_vec(DEPLOY, num_envs=N_ENVS, vectorization_mode="vector_entry_point", **VEC)
    singles = make_singles(VEC)
    v_obs, v_info = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert_obs_equal(v_obs[i], obs, f"reset env {i}")
        assert_info_equal({k: v_info[k][i] for k in info}, info, f"reset env {i}")
    done = [False] * N_ENVS
    autoresets = truncations = 0
    percentiles = set()
    for t in range(25):  # episodes of 10 steps: two autoresets per sub-environment
        actions = per_env_actions(action_rng)
        out = vec.step(actions)
        truncations += int(np.sum(out[3]))
        autoresets += check_native_step(
            out, singles, done, actions, assert_obs_equal, assert_info_equal, t
        )
        percentiles |= set(out[4]["wind_percentile"].tolist())
    assert truncations == 2 * N_ENVS, f"{truncations} truncations in 25 steps"
    assert autoresets == 2 * N_ENVS, f"{autoresets} autoresets in 25 steps"
    assert len(percentiles) > 1, f"every episode drew the same percentile: {percentiles}"
    vec.close()


def test_native_vector_seed_list_and_unseeded_reset(assert_obs_equal):
    vec = gym.make_vec(DEPLOY, num_envs=N_ENVS, vectorization_mode="vector_entry_point", **VEC)
    singles = make_singles(VEC)
    seeds = [7, 3, 42]
    v_obs, v_info = vec.reset(seed=seeds)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seeds[i])
        assert_obs_equal(v_obs[i], obs, f"seed list env {i}")
    # A plain reset() continues each sub-environment's generator like a single env's reset().
    for _ in range(3):
        v_obs, v_info = vec.reset()
        for i, env in enumerate(singles):
            obs, info = env.reset()
            assert v_info["wind_percentile"][i] == info["wind_percentile"], f"env {i}"
            assert_obs_equal(v_obs[i], obs, f"unseeded reset env {i}")
    vec.close()


def test_native_vector_matches_single_envs_with_staggered_episodes(
    action_rng, assert_obs_equal, assert_info_equal
):
    """Episodes that end at different steps: sub-env 1 is restarted on station mid-episode
    (a partial reset through ``reset_mask``), succeeds at its first step and autoresets while
    the others are mid-episode; later the others truncate while it is mid-episode."""
    seed = 5
    vec = gym.make_vec(DEPLOY, num_envs=N_ENVS, vectorization_mode="vector_entry_point", **STAGGER)
    singles = make_singles(STAGGER)
    vec.reset(seed=seed)
    for i, env in enumerate(singles):
        env.reset(seed=seed + i)
    done = [False] * N_ENVS
    terminations = 0
    for t in range(22):
        if t == 3:
            mask = np.array([False, True, False])
            v_obs, _ = vec.reset(options={"reset_mask": mask, **ON_STATION})
            obs, _ = singles[1].reset(options=ON_STATION)
            assert_obs_equal(v_obs[1], obs, "partial reset env 1")
        actions = per_env_actions(action_rng)
        if t == 3:
            actions[1] = [0.0, -1.0]  # hold the winch: the balloon is on station and settled
        out = vec.step(actions)
        terminations += int(np.sum(out[2]))
        check_native_step(out, singles, done, actions, assert_obs_equal, assert_info_equal, t)
    assert terminations >= 1, "sub-env 1 did not terminate (success) after its partial reset"
    vec.close()


# --------------------------------------------------------------------------- SB3 adapter


def check_sb3_step(vec_out, singles, actions, check_obs, check_info, t):
    v_obs, v_rew, v_done, v_infos = vec_out
    n_done = 0
    for i, env in enumerate(singles):
        where = f"step {t} env {i}"
        obs, rew, te, tr, info = env.step(actions[i])
        assert v_rew[i] == np.float32(rew), f"{where}: reward {v_rew[i]!r} vs single {rew!r}"
        assert bool(v_done[i]) == (te or tr), f"{where}: done {v_done[i]} vs {(te, tr)}"
        v_info = dict(v_infos[i])
        if te or tr:
            n_done += 1
            assert "terminal_observation" in v_info, f"{where}: no terminal_observation"
            check_obs(v_info.pop("terminal_observation"), obs, f"{where} terminal obs")
            assert v_info.pop("TimeLimit.truncated") == (tr and not te), (
                f"{where}: TimeLimit.truncated wrong for terminated={te}, truncated={tr}"
            )
            obs, _ = env.reset()  # same-step autoreset
        else:
            assert "terminal_observation" not in v_info, f"{where}: early terminal_observation"
        check_obs(v_obs[i], obs, where)
        check_info(v_info, info, where)
    return n_done


def test_sb3_adapter_is_a_vec_env():
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS, **VEC)
    assert isinstance(vec, VecEnv)
    assert vec.num_envs == N_ENVS
    assert vec.observation_space.shape == (24,) and vec.action_space.shape == (2,)
    vec.seed(0)
    obs = vec.reset()
    assert obs.shape == (N_ENVS, 24) and obs.dtype == np.float32, (obs.shape, obs.dtype)
    vec.step_async(np.zeros((N_ENVS, 2), np.float32))
    obs, rew, done, infos = vec.step_wait()
    assert rew.shape == (N_ENVS,) and done.shape == (N_ENVS,) and len(infos) == N_ENVS
    with pytest.raises(ValueError, match="task"):
        make_sb3_vec_env("launch", num_envs=2)
    with pytest.raises(ValueError, match=r"\(2,\)"):
        vec.step(np.zeros((N_ENVS, 3), np.float32))
    vec.close()


def test_sb3_adapter_matches_single_envs_across_autoresets(
    action_rng, assert_obs_equal, assert_info_equal
):
    seed = 200
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS, **VEC)
    singles = make_singles(VEC)
    vec.seed(seed)
    v_obs = vec.reset()
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert_obs_equal(v_obs[i], obs, f"reset env {i}")
        assert_info_equal(vec.reset_infos[i], info, f"reset info env {i}")
    dones = 0
    for t in range(25):
        actions = per_env_actions(action_rng)
        dones += check_sb3_step(
            vec.step(actions), singles, actions, assert_obs_equal, assert_info_equal, t
        )
    assert dones == 2 * N_ENVS, f"{dones} episode ends in 25 steps of 10-step episodes"
    # seed() applies at the next reset only, and then replays the same start.
    vec.seed(seed)
    v_obs = vec.reset()
    for i in range(N_ENVS):
        obs, _ = singles[i].reset(seed=seed + i)
        assert_obs_equal(v_obs[i], obs, f"reseeded env {i}")
    vec.close()


def test_sb3_adapter_set_options_per_env(assert_obs_equal, assert_info_equal):
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS, **STAGGER)
    singles = make_singles(STAGGER)
    vec.seed(3)
    vec.set_options([{}, ON_STATION, {"wind_percentile": 95}])
    v_obs = vec.reset()
    expected_options = [None, ON_STATION, {"wind_percentile": 95}]
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=3 + i, options=expected_options[i])
        assert_obs_equal(v_obs[i], obs, f"env {i}")
        assert_info_equal(vec.reset_infos[i], info, f"env {i}")
    assert vec.reset_infos[1]["cable_length_m"] == pytest.approx(32_000.0)
    assert vec.reset_infos[2]["wind_percentile"] == 95.0
    vec.close()


def test_sb3_adapter_matches_single_envs_with_staggered_episodes(
    action_rng, assert_obs_equal, assert_info_equal
):
    """Sub-env 1 starts on station and succeeds at its first step (same-step autoreset while
    sub-envs 0 and 2 are mid-episode); later 0 and 2 truncate while 1 is mid-episode."""
    seed = 9
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS, **STAGGER)
    singles = make_singles(STAGGER)
    vec.seed(seed)
    vec.set_options([{}, ON_STATION, {}])
    vec.reset()
    for i, env in enumerate(singles):
        env.reset(seed=seed + i, options=ON_STATION if i == 1 else None)
    dones = 0
    for t in range(14):
        actions = per_env_actions(action_rng)
        if t == 0:
            actions[1] = [0.0, -1.0]
        dones += check_sb3_step(
            vec.step(actions), singles, actions, assert_obs_equal, assert_info_equal, t
        )
    assert dones >= 3, f"{dones} episode ends"
    vec.close()


def test_retrieve_vector_env_with_staggered_resets_matches_single_envs():
    """A retrieval sub-environment that resets alone keeps the others' episodes intact."""
    kwargs = {"initial_cable_length_m": 2000.0, "max_episode_s": 60.0}
    vec = gym.make_vec(
        "tether_gym/Retrieve-v2", num_envs=2, vectorization_mode="vector_entry_point", **kwargs
    )
    singles = [gym.make("tether_gym/Retrieve-v2", **kwargs) for _ in range(2)]
    v_obs, _ = vec.reset(seed=3)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(v_obs[i], e.reset(seed=3 + i)[0], err_msg=f"reset env {i}")
    actions = np.array([[-0.5, -1.0], [-0.2, 0.3]], dtype=np.float32)
    for step in range(3):
        v_obs, v_rew, *_ = vec.step(actions)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(actions[i])
            np.testing.assert_array_equal(v_obs[i], o, err_msg=f"step {step} env {i}")
            assert v_rew[i] == r, (step, i, v_rew[i], r)
    # Reset env 1 alone; env 0 continues its episode unchanged.
    v_obs, _ = vec.reset(seed=[None, 11], options={"reset_mask": np.array([False, True])})
    o1, _ = singles[1].reset(seed=11)
    np.testing.assert_array_equal(v_obs[1], o1)
    for step in range(3):
        v_obs, v_rew, *_ = vec.step(actions)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(actions[i])
            np.testing.assert_array_equal(v_obs[i], o, err_msg=f"after reset, step {step} env {i}")
            assert v_rew[i] == r, (step, i, v_rew[i], r)
    vec.close()


def test_empty_reset_mask_is_a_no_op_and_step_before_reset_is_an_error():
    from tether_gym.envs.vector import DeployVectorEnv

    env = DeployVectorEnv(3)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((3, 2), np.float32))
    env.reset(seed=0)
    obs, _r, _te, _tr, _info = env.step(np.zeros((3, 2), np.float32))
    obs2, info = env.reset(options={"reset_mask": np.zeros(3, bool)})
    np.testing.assert_array_equal(obs, obs2)
    assert info["altitude_m"].shape == (3,)


# --------------------------------------------------------------------------- bad arguments

NOT_NUM_ENVS = [True, np.bool_(True), 1.5, "3", None]  # a bool would make one env
OUT_OF_RANGE_NUM_ENVS = [0, -1, 2**16 + 1, 10**12]  # 10**12 used to be a MemoryError


@pytest.mark.parametrize("num_envs", NOT_NUM_ENVS, ids=["bool", "np.bool_", "float", "str", "None"])
def test_num_envs_must_be_an_int(num_envs):
    from tether_gym.envs.vector import DeployVectorEnv

    match = r"num_envs must be an int in \[1, 65536\]"
    with pytest.raises(TypeError, match=match):
        DeployVectorEnv(num_envs)
    with pytest.raises(TypeError, match=match):
        gym.make_vec(DEPLOY, num_envs, vectorization_mode="vector_entry_point")
    with pytest.raises(TypeError, match=match):
        make_sb3_vec_env("deploy", num_envs)


@pytest.mark.parametrize("num_envs", OUT_OF_RANGE_NUM_ENVS)
def test_num_envs_must_be_in_range(num_envs):
    from tether_gym.envs import MAX_NUM_ENVS, DeployVectorEnv

    assert MAX_NUM_ENVS == 2**16
    match = r"num_envs must be in \[1, 65536\], got " + str(num_envs)
    with pytest.raises(ValueError, match=match):
        DeployVectorEnv(num_envs)
    with pytest.raises(ValueError, match=match):
        make_sb3_vec_env("deploy", num_envs)


def test_num_envs_takes_numpy_integers():
    from tether_gym.envs.vector import DeployVectorEnv

    vec = DeployVectorEnv(np.int64(2))
    assert type(vec.num_envs) is int and vec.num_envs == 2
    sb3 = make_sb3_vec_env("deploy", np.uint8(2))
    assert type(sb3.num_envs) is int and sb3.num_envs == 2


ACCEPTED = r"seed must be None, an int >= 0 or a sequence of 3 ints >= 0 or None"


@pytest.mark.parametrize(
    ("seed", "error", "match"),
    [
        # Was "'float' object is not iterable".
        pytest.param(1.5, TypeError, ACCEPTED + r".*got 1\.5 \(float\)", id="float"),
        pytest.param(np.random.default_rng(0), TypeError, ACCEPTED + ".*Generator", id="rng"),
        pytest.param(True, TypeError, ACCEPTED + ".*got True", id="bool"),
        pytest.param("abc", TypeError, ACCEPTED + ".*got 'abc'", id="str"),
        pytest.param({1, 2, 3}, TypeError, ACCEPTED + r".*\(set\)", id="set"),
        pytest.param(np.zeros((3, 1), int), TypeError, ACCEPTED + r".*\(3, 1\)", id="2-D"),
        pytest.param(-1, ValueError, ACCEPTED + ".*got -1", id="negative"),  # as Gymnasium
        pytest.param([1, 2], ValueError, ACCEPTED + ".*got a sequence of 2", id="length"),
        pytest.param([1, -2, 3], ValueError, r"seed\[1\] .* >= 0, got -2", id="item<0"),
        pytest.param([1, 2.5, 3], TypeError, r"seed\[1\] .* >= 0, got 2\.5", id="item-float"),
        pytest.param([1, None, False], TypeError, r"seed\[2\] .* got False", id="item-bool"),
    ],
)
def test_vector_reset_refuses_bad_seeds(seed, error, match):
    from tether_gym.envs.vector import DeployVectorEnv

    vec = DeployVectorEnv(N_ENVS)
    with pytest.raises(error, match=match):
        vec.reset(seed=seed)


def test_vector_reset_takes_numpy_seeds(assert_obs_equal):
    from tether_gym.envs.vector import DeployVectorEnv

    vec = DeployVectorEnv(N_ENVS, **VEC)
    ref, _ = vec.reset(seed=[4, 5, 6])
    for seed in (4, np.int64(4), np.array([4, 5, 6]), (np.uint8(4), 5, np.int32(6))):
        obs, _ = vec.reset(seed=seed)
        assert_obs_equal(obs, ref, f"seed={seed!r}")
    assert vec.get_attr("np_random_seed") == (4, 5, 6)


@pytest.mark.parametrize(
    ("seed", "error", "match"),
    [
        pytest.param(1.5, TypeError, r"got 1\.5 \(float\)", id="float"),
        pytest.param(True, TypeError, "got True", id="bool"),
        pytest.param(np.random.default_rng(0), TypeError, "Generator", id="rng"),
        pytest.param([1, 2, 3], TypeError, r"got \[1, 2, 3\]", id="list"),
        pytest.param(-1, ValueError, "got -1", id="negative"),
    ],
)
def test_sb3_seed_refuses_bad_seeds(seed, error, match):
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS)
    with pytest.raises(error, match="seed must be None or an int >= 0, .*" + match):
        vec.seed(seed)


def test_sb3_seed_takes_a_numpy_integer():
    vec = make_sb3_vec_env("deploy", num_envs=N_ENVS)
    seeds = vec.seed(np.int64(7))
    assert seeds == [7, 8, 9] and all(type(s) is int for s in seeds), seeds
    vec.reset()  # np.int64 + i was a gymnasium Error ("Seed must be a python integer") here
    assert vec.get_attr("np_random_seed") == [7, 8, 9]
