"""The acceptance test of the tasks-as-plug-ins refactor: seeded episodes hash as before it.

The digests below were generated on main at 48bb23f (before ``tether_gym.tasks`` existed) by
``python tests/tasks/test_bit_identity.py``: sha256 over every step's observation, reward,
flags and info (keys in order, dtypes and bytes) of Deploy-v1 and Retrieve-v1, random and
constant actions, gusts on and off, single env (``gymnasium.make``), the native vector env
(``gymnasium.make_vec``, 8 envs) and the SB3 adapter. A refactor that changes one bit of one
episode, one info key or its order fails here.
"""

from __future__ import annotations

import hashlib
import sys

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the environments)

DEPLOY, RETRIEVE = "tether_gym/Deploy-v1", "tether_gym/Retrieve-v1"
CONSTANT = {DEPLOY: (0.6, -1.0), RETRIEVE: (-0.4, 0.05)}
FIXED = {"reel-in": (-1.0, 0.0), "pay-out": (1.0, -1.0), "vent": (0.0, 1.0)}


def _feed(h, value) -> None:
    a = np.asarray(value)
    h.update(a.dtype.str.encode())
    h.update(str(a.shape).encode())
    if a.dtype == object:
        for v in a.reshape(-1):
            _feed(h, np.zeros(0) if v is None else v)
    else:
        h.update(np.ascontiguousarray(a).tobytes())


def _feed_info(h, info: dict) -> None:
    for key, value in info.items():
        h.update(key.encode())
        if isinstance(value, dict):
            _feed_info(h, value)
        else:
            _feed(h, value)


def _actions(kind: str, env_id: str, shape, rng) -> np.ndarray:
    if kind == "random":
        return rng.uniform(-1.2, 1.2, size=shape)
    a = FIXED[kind] if kind in FIXED else CONSTANT[env_id]
    return np.broadcast_to(np.asarray(a, dtype=np.float64), shape).copy()


def single_digest(env_id: str, kind: str, steps: int = 120, **options) -> str:
    h = hashlib.sha256()
    env = gym.make(env_id, **options)
    rng = np.random.default_rng(7)
    obs, info = env.reset(seed=3)
    _feed(h, obs)
    _feed_info(h, info)
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(_actions(kind, env_id, (2,), rng))
        for v in (obs, np.float64(reward), term, trunc):
            _feed(h, v)
        _feed_info(h, info)
        if term or trunc:
            obs, info = env.reset()
            _feed(h, obs)
            _feed_info(h, info)
    env.close()
    return h.hexdigest()


def vector_digest(env_id: str, kind: str, steps: int = 80, num_envs: int = 8, **options) -> str:
    h = hashlib.sha256()
    env = gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point", **options)
    rng = np.random.default_rng(11)
    obs, info = env.reset(seed=5)
    _feed(h, obs)
    _feed_info(h, info)
    for _ in range(steps):
        out = env.step(_actions(kind, env_id, (num_envs, 2), rng))
        for v in out[:4]:
            _feed(h, v)
        _feed_info(h, out[4])
    env.close()
    return h.hexdigest()


def sb3_digest(task: str, steps: int = 60, num_envs: int = 4, **options) -> str:
    from tether_gym.envs import make_sb3_vec_env

    h = hashlib.sha256()
    env = make_sb3_vec_env(task, num_envs, **options)
    env.seed(9)
    rng = np.random.default_rng(13)
    _feed(h, env.reset())
    for _ in range(steps):
        obs, reward, dones, infos = env.step(rng.uniform(-1.2, 1.2, size=(num_envs, 2)))
        for v in (obs, reward, dones):
            _feed(h, v)
        for info in infos:
            _feed_info(h, info)
    env.close()
    return h.hexdigest()


CASES = {
    # name: (kind of run, env id or task, actions, options)
    "deploy-random": ("single", DEPLOY, "random", {}),
    "deploy-random-gusts": ("single", DEPLOY, "random", {"gusts": True}),
    "deploy-constant": ("single", DEPLOY, "constant", {}),
    "deploy-const-gust-short": (
        "single",
        DEPLOY,
        "constant",
        {"gusts": True, "max_episode_s": 400.0, "wind_percentile": (75.0, 95.0)},
    ),
    "retrieve-random": ("single", RETRIEVE, "random", {}),
    "retrieve-random-gusts": ("single", RETRIEVE, "random", {"gusts": True}),
    "retrieve-constant": ("single", RETRIEVE, "constant", {"observe_wind_percentile": True}),
    "retrieve-const-gust-short": (
        "single",
        RETRIEVE,
        "constant",
        {"gusts": True, "max_episode_s": 300.0, "wind_percentile_range": (60.0, 95.0)},
    ),
    "deploy-vec-random-gusts": (
        "vector",
        DEPLOY,
        "random",
        {"gusts": True, "wind_percentile_range": (50.0, 99.0), "max_episode_s": 500.0},
    ),
    "deploy-vec-constant": ("vector", DEPLOY, "constant", {}),
    "retrieve-vec-random": (
        "vector",
        RETRIEVE,
        "random",
        {"max_episode_s": 300.0, "autoreset_mode": "SameStep"},
    ),
    "retrieve-vec-const-gusts": ("vector", RETRIEVE, "constant", {"gusts": True}),
    "deploy-vec40-random-gusts": (  # the threaded kernel (B >= 32)
        "vector",
        DEPLOY,
        "random",
        {"gusts": True, "num_envs": 40, "max_episode_s": 300.0},
    ),
    # Episodes that end: success at the drum, success on a low target, out of lift, a break.
    "retrieve-success": (
        "single",
        RETRIEVE,
        "reel-in",
        {"initial_cable_length_m": 600.0},
    ),
    "deploy-success": (
        "single",
        DEPLOY,
        "pay-out",
        {"target_altitude_m": 2000.0, "station_window_s": 60.0},
    ),
    "deploy-grounded": (
        "single",
        DEPLOY,
        "vent",
        {"initial_helium": 0.5, "control_interval_s": 60.0},
    ),
    "retrieve-break-gusts": (
        "single",
        RETRIEVE,
        "reel-in",
        {"wind_percentile": 95.0, "control_interval_s": 60.0, "gusts": True, "steps": 110},
    ),
    "deploy-sb3-gusts": ("sb3", "deploy", "random", {"gusts": True, "max_episode_s": 200.0}),
    "retrieve-sb3": ("sb3", "retrieve", "random", {"max_episode_s": 200.0}),
}

GOLDEN: dict[str, str] = {
    "deploy-constant": "ade83a9cf7b56e0eb8b62db84f5a1cc6a36409152462e3edfdfc27301d12bff6",
    "deploy-const-gust-short": "b1f295f1648f613cdcb69e0dac8378adc29312029ddbbce192a1083ac6cdb1f2",
    "deploy-grounded": "7ae69f2564318cb0a65a5297ad495cee9c5668b78dd58bd6399717e6a5443a80",
    "deploy-random": "c23cd1f1dd0c9f5a7cc47e440fbc8336be3e360927a6b193a91b52e277751125",
    "deploy-random-gusts": "38c4a3322a4bd85fa2fd2c6390661893b2e0959e9037e60476758f97a24b8574",
    "deploy-sb3-gusts": "d3f59bc54d46e3cc204560f166007240ba8a9d5a389bcbb2fc12cdae80e8f0f0",
    "deploy-success": "82846672fdded4de7fee92fa120eb18d62381afd2361314484257c3cb427b9c4",
    "deploy-vec-constant": "cd8655fc704126c7ee7c8bda538944a72539c55f3b344c51101e67d0ff87f97d",
    "deploy-vec-random-gusts": "0036c86d62ffb796301633c1412fb2f7737983f857e4cceb506c5e581a8b5c07",
    "deploy-vec40-random-gusts": "e7c7c769d11cfd5d243a19cd32acec704e71b27e259a635d0368ba0353607ca4",
    "retrieve-break-gusts": "d0118ca809286b5459cb85704622c5a434983ad5e5fc8e944fb282b63b6de50f",
    "retrieve-constant": "504a68b654cfe7707441d1c35d130146dd5158159fbe07b8078acaad5a6ec649",
    "retrieve-const-gust-short": "f4213e3b5c2a3b205b8a04a55a8fc654bb241d1bdb0fdf01fcec66fc72243d0a",
    "retrieve-random": "5844a074d3af918cc3fb7ec3576be6ff63a1f3a7442a40bf90d347d80ebcf86b",
    "retrieve-random-gusts": "99051d835345a6de17f6fca4534a58b0d97d6a081c8d95c3851d1b9960c7710e",
    "retrieve-sb3": "728c7d6d0dd294bd2d9244ee52ea685e7a2ec60ae764c54054e16960f4712bf3",
    "retrieve-success": "d892938115a0b24cd9c5ba8339be2add20472981de8df1dfeea4285ac1667c09",
    "retrieve-vec-const-gusts": "e07e4b6b3138d3ea0f37dac521e53c22466914774f793958d5c36a69be591a1d",
    "retrieve-vec-random": "20ae8b95ce3675c72a201a1e6b96d4a298cef255d302e9edad91cb21f035c162",
}


def digest(name: str) -> str:
    how, target, kind, options = CASES[name]
    options = dict(options)
    if how == "single":
        return single_digest(target, kind, **options)
    if how == "vector":
        return vector_digest(target, kind, **options)
    return sb3_digest(target, **options)


@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episodes_hash_as_before_the_refactor(name):
    assert digest(name) == GOLDEN[name], f"{name}: the episodes changed"


if __name__ == "__main__":  # print the table of digests (for regenerating GOLDEN)
    names = sys.argv[1:] or sorted(CASES)
    for n in names:
        print(f'    "{n}": "{digest(n)}",')
