"""Seeded episodes hash as recorded: the tasks refactor's acceptance test, now a regression guard.

sha256 over every step's observation, reward, flags and info (keys in order, dtypes and bytes)
of Deploy-v1 and Retrieve-v1, random and constant actions, gusts on and off, single env
(``gymnasium.make``), the native vector env (``gymnasium.make_vec``, 8 and 40 envs) and the
SB3 adapter, with episodes that succeed, break and ground. The digests were first made on main
at 48bb23f, before ``tether_gym.tasks`` existed, and matched the refactored tree; they were
regenerated deliberately when the engine's integration rules changed (the acceleration shift
at ramp ends, 7 s ramp steps, the 0.04 rad Jacobian rule), and when the equilibrium solve moved
from the numpy evaluation to the compiled one (reset states 1 ulp apart in the link angles;
nine digests changed, eight of them retrievals), by ``python tests/tasks/test_bit_identity.py``.
A change of one bit of one episode, one info key or its order fails here; a deliberate
numerical change regenerates the table and says so in its commit.

Bit-identity is promised on one machine: numba compiles for the host CPU, so another CPU model
(or numpy/numba version) may round differently. The digests are checked where the platform
matches :data:`PLATFORM`, the one they were made on, and skipped elsewhere with the reason.
"""

from __future__ import annotations

import hashlib
import sys

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the environments)


def platform_key() -> str:
    """Host CPU as LLVM names it, machine, numpy and numba versions: what rounding depends on."""
    import platform

    import llvmlite.binding
    import numba

    cpu = llvmlite.binding.get_host_cpu_name()
    return f"{cpu}/{platform.machine()}/numpy {np.__version__}/numba {numba.__version__}"


PLATFORM = "rocketlake/x86_64/numpy 2.4.6/numba 0.68.1"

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
    "deploy-const-gust-short": "0880d5f114b1092db0324407b572981bf1489022a6f47b9642ecfc9b2adbd607",
    "deploy-constant": "6156a9d1695d425abef98bb659dc2f3b8d19b6107fa937e540794398740183ce",
    "deploy-grounded": "03be8cc90740b3e189ea4ef1e8fcff0b01f179367bfaa6c74ad9ab7550e84856",
    "deploy-random": "905bd5778e3ac791f6e451f584bba424f9b5ee59406520c40db054b2e920d9ec",
    "deploy-random-gusts": "080410e605756a829ff11720e499cb5798c63b1a7dfc30746a5048a2d8f2dc5e",
    "deploy-sb3-gusts": "7bd55ed4284976abb125e568f916bcca3bcc28bf365e1a5169cd8a28ca16c186",
    "deploy-success": "9c361fcdb10ec655c7367ec4ed304c36a1212bd235187617ce67cbbf7aa69a5a",
    "deploy-vec-constant": "59a13942425ddd5affc8fa94394c2e7cbba996e09384fa6109b0ed37047255f4",
    "deploy-vec-random-gusts": "eb73399e5bed7f62469384e5d983e08322c1278236338e4102323bd31645ca02",
    "deploy-vec40-random-gusts": "a72666a5e7872e13c476a3bb18511c49a2377f7b1c3a9ef82634c93a06b4c0aa",
    "retrieve-break-gusts": "c647539dc0c669694ff5d4acd959e5aef6a3e80fb5dda2b901a32f08de54d758",
    "retrieve-const-gust-short": "0fef0365ee84a7e4fcc098a86adba039c930bd4847c39739c97b236c8397e972",
    "retrieve-constant": "a36030a62351801c1fb7203dd7fad861ed93d8e09cc535445f544b64b9785f30",
    "retrieve-random": "615454d59b7a0fc3fe62f2d6a9f5b74005fa32fca3758b81063420798860fb6c",
    "retrieve-random-gusts": "f3b7d20a25dd883fd953a168f968486bcf1ef1199ee4afe6d436ec5caadeefaa",
    "retrieve-sb3": "0d31db3204793a8580d3a3fd7863524f2c482eef3446bcfa511724521476639b",
    "retrieve-success": "9d8268dfc9d2537ad63918a3e2ae695c5e75ede6da024d12d94b1b690f9a3d7a",
    "retrieve-vec-const-gusts": "47a6af5d7137b1eb36133428f0f24f47014f0095f240ecde0ffaa28483c1808f",
    "retrieve-vec-random": "146ca7a8a32160a6c22c98e2166125de2f2e8819a8a0fa3e0874619b124c9e1c",
}


def digest(name: str) -> str:
    how, target, kind, options = CASES[name]
    options = dict(options)
    if how == "single":
        return single_digest(target, kind, **options)
    if how == "vector":
        return vector_digest(target, kind, **options)
    return sb3_digest(target, **options)


@pytest.mark.slow  # 19 whole seeded episodes, ~1.5 min cold: run by CI's slow group
@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episodes_hash_as_before_the_refactor(name):
    if platform_key() != PLATFORM:
        pytest.skip(f"digests made on {PLATFORM}, this is {platform_key()}")
    assert digest(name) == GOLDEN[name], f"{name}: the episodes changed"


if __name__ == "__main__":  # print the table of digests (for regenerating GOLDEN)
    names = sys.argv[1:] or sorted(CASES)
    print(f"# PLATFORM = {platform_key()!r}")
    for n in names:
        print(f'    "{n}": "{digest(n)}",')
