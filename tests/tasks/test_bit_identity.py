"""Seeded episodes as recorded: the tasks refactor's acceptance test, now a regression guard.

The runs (:data:`CASES`): Deploy-v2 and Retrieve-v2, random and constant actions, gusts on and
off, single env (``gymnasium.make``), the native vector env (``gymnasium.make_vec``, 8 and 40
envs) and the SB3 adapter, with episodes that succeed, break and ground. Each case is checked
by two tests, on every platform (the slow group skips nothing).

* Bit identity. sha256 over every step's observation, reward, flags and info (keys in order,
  dtypes and bytes) equals the platform's digest: :data:`GOLDEN` holds a table per platform
  (:func:`platform_key`: the CPU numba compiles for, the machine, numpy and numba versions),
  since another CPU rounds differently (11 of the 19 v1 digests differed between rocketlake
  and znver1; the v2 tables, regenerated for v2's episode semantics on 2026-12-18, exist for
  znver1 only, so rocketlake runs the portable check until its table is pasted). A change
  of one bit of one episode, one info key or its order fails here. On a
  platform with no table the test checks what it can without one: a second run of the case
  in the process hashes the same (the episodes are reproducible there).
* The portable check. The run's compact record (:class:`Run`: per reset or step the
  observations, rewards, terminated/truncated flags and the info entries :data:`INFO_FLOATS`
  and :data:`INFO_FLAGS`) matches the committed reference, ``reference/bit_identity.npz``
  (427 kB), within :data:`TOLERANCE`: the largest difference over the quantity's scale in
  the case, 1e-9 for the float64 quantities, 1e-6 for the float32 observations, flags exact
  (see :func:`compare` for an event that could flip).

The tolerance was measured. Numba's kernels are compiled without fastmath, so LLVM fuses and
reorders no floating-point operation and the CPU target changes no bit (``NUMBA_CPU_NAME=
generic``, no AVX and no FMA, and ``haswell`` gave znver1's records exactly); CPUs differ in
the math library's last bits instead (glibc's libm picks FMA variants of exp, log, pow, sin,
cos, atan2 by CPU; numpy dispatches its loops on the CPU, AVX-512 ones on rocketlake). Another
CPU is emulated by glibc's libm without its FMA/AVX2 variants (:data:`EMULATION`)::

    GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA NUMBA_CACHE_DIR=/tmp/nofma \
        python tests/tasks/test_bit_identity.py --measure

Over the 19 cases against znver1's reference the largest differences over the quantity's
scale were 4.8e-12 (rewards), 1.2e-12 (tension_ratio_peak), 2.6e-14 (altitude_m) and 2.2e-8
(the float32 observations: one ulp flipped), with no flag flipped; the same with
``NUMBA_CPU_NAME=generic`` added. The tolerance leaves a margin of 200x (45x on the
observations). The runs (60 to 120 steps) do not grow the differences past that, so every
step is compared. Under ``NUMBA_CPU_NAME=generic`` with that emulation (a platform key with
no digests) ``pytest -m slow`` passes all 38 tests. A physics change of one part in a
million (the helium gas constant, in a scratch copy) moved every case by 28x the tolerance
or more (at least, retrieve-success's tension_ratio_peak by 2.8e-8; at most,
deploy-grounded's altitude by 8.5e-6).

:func:`platform_key` does not name the C library: a platform of a known key with another
glibc may fail its digests and pass the portable check; print its table there.

The digests were first made on main at 48bb23f, before ``tether_gym.tasks`` existed, and
matched the refactored tree; they were regenerated deliberately when the engine's integration
rules changed (the acceleration shift at ramp ends, 7 s ramp steps, the 0.04 rad Jacobian
rule), and when the equilibrium solve moved from the numpy evaluation to the compiled one.

Regenerating, after a deliberate numerical change (say so in the commit)::

    python tests/tasks/test_bit_identity.py --write

writes the reference, prints this platform's digest table (paste it into :data:`GOLDEN`) and
re-measures the new reference under :data:`EMULATION`, failing if a difference exceeds the
tolerance or a flag flips. Drop the tables of the platforms it was not run on: they are stale,
and those platforms fall back to the portable check until someone there pastes the table that
``python tests/tasks/test_bit_identity.py`` prints.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import os
import re
import subprocess
import sys
import zipfile
from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the environments)

REFERENCE = Path(__file__).resolve().with_name("reference") / "bit_identity.npz"
"""The compact records of the 19 runs, made on one platform with :func:`write_reference`."""


def platform_key() -> str:
    """The CPU numba compiles for (LLVM's name; ``NUMBA_CPU_NAME`` and ``NUMBA_CPU_FEATURES``
    override it, as numba's), machine, numpy and numba versions: what rounding depends on."""
    import platform

    import llvmlite.binding
    import numba
    from numba.core import config

    cpu = config.CPU_NAME or llvmlite.binding.get_host_cpu_name()
    if os.environ.get("NUMBA_CPU_FEATURES") is not None:
        cpu += f"[{config.CPU_FEATURES}]"
    return f"{cpu}/{platform.machine()}/numpy {np.__version__}/numba {numba.__version__}"


DEPLOY, RETRIEVE = "tether_gym/Deploy-v2", "tether_gym/Retrieve-v2"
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


INFO_FLOATS = ("altitude_m", "tension_ratio_peak")
"""The info entries the reference keeps as numbers (NaN where an info lacks them)."""
INFO_FLAGS = ("is_success", "broken", "ground_contact")
"""The info entries the reference keeps as flags (False where an info lacks them)."""
FLOATS = ("obs", "reward", *INFO_FLOATS)
FLAGS = ("terminated", "truncated", *INFO_FLAGS)
FIELDS = ("reset", *FLOATS, *FLAGS)
"""A record's arrays: ``reset`` (R,) marks the rows a reset returned; ``obs`` (R, n, obs_dim)
in the observation's own dtype (float32: kept exactly); the others (R, n), float64 or bool,
for R resets and steps of n envs. The SB3 adapter's ``terminated`` holds its ``dones``, its
``truncated`` the infos' ``TimeLimit.truncated``."""


class Run:
    """A seeded run as the digest sees it (every value fed to a sha256, in order) and as the
    reference keeps it (:data:`FIELDS`, one row per reset or step)."""

    def __init__(self, num_envs: int = 1) -> None:
        self.sha = hashlib.sha256()
        self.num_envs = num_envs
        self.rows: list[dict[str, np.ndarray]] = []

    def reset(self, obs, info: dict | None = None) -> None:
        _feed(self.sha, obs)
        if info is not None:
            _feed_info(self.sha, info)
        self._keep(True, obs, None, (), info)

    def step(self, obs, reward, flags: tuple, info: dict | list[dict]) -> None:
        for v in (obs, reward, *flags):
            _feed(self.sha, v)
        for one in info if isinstance(info, list) else [info]:
            _feed_info(self.sha, one)
        self._keep(False, obs, reward, flags, info)

    def _keep(self, reset: bool, obs, reward, flags: tuple, info) -> None:
        n = self.num_envs

        def entry(key: str, missing, dtype) -> np.ndarray:
            if info is None:
                value = missing
            elif isinstance(info, list):
                value = [one.get(key, missing) for one in info]
            else:
                value = info.get(key, missing)
            return np.broadcast_to(np.asarray(value, dtype=dtype), (n,)).copy()

        def flag(i: int) -> np.ndarray:
            if i < len(flags):
                return np.broadcast_to(np.asarray(flags[i], dtype=bool), (n,)).copy()
            return entry("TimeLimit.truncated", False, bool) if flags else np.zeros(n, bool)

        row = {"reset": np.bool_(reset), "obs": np.asarray(obs).reshape(n, -1).copy()}
        row["reward"] = np.full(n, np.nan) if reward is None else np.asarray(reward, np.float64)
        row["reward"] = np.broadcast_to(row["reward"], (n,)).copy()
        row["terminated"], row["truncated"] = flag(0), flag(1)
        row.update({key: entry(key, np.nan, np.float64) for key in INFO_FLOATS})
        row.update({key: entry(key, False, bool) for key in INFO_FLAGS})
        self.rows.append(row)

    @property
    def digest(self) -> str:
        return self.sha.hexdigest()

    def record(self, envs: tuple[int, ...] | None = None) -> dict[str, np.ndarray]:
        """The run's compact record: :data:`FIELDS`, stacked over its rows (of these envs)."""
        out = {key: np.stack([row[key] for row in self.rows]) for key in FIELDS}
        if envs is not None:
            out = {key: a if key == "reset" else a[:, list(envs)] for key, a in out.items()}
        return out


def _actions(kind: str, env_id: str, shape, rng) -> np.ndarray:
    if kind == "random":
        return rng.uniform(-1.2, 1.2, size=shape)
    a = FIXED[kind] if kind in FIXED else CONSTANT[env_id]
    return np.broadcast_to(np.asarray(a, dtype=np.float64), shape).copy()


def single_run(env_id: str, kind: str, steps: int = 120, **options) -> Run:
    rec = Run()
    env = gym.make(env_id, **options)
    rng = np.random.default_rng(7)
    rec.reset(*env.reset(seed=3))
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(_actions(kind, env_id, (2,), rng))
        rec.step(obs, np.float64(reward), (term, trunc), info)
        if term or trunc:
            rec.reset(*env.reset())
    env.close()
    return rec


def vector_run(env_id: str, kind: str, steps: int = 80, num_envs: int = 8, **options) -> Run:
    rec = Run(num_envs)
    env = gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point", **options)
    rng = np.random.default_rng(11)
    rec.reset(*env.reset(seed=5))
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(_actions(kind, env_id, (num_envs, 2), rng))
        rec.step(obs, reward, (term, trunc), info)
    env.close()
    return rec


def sb3_run(task: str, steps: int = 60, num_envs: int = 4, **options) -> Run:
    from tether_gym.envs import make_sb3_vec_env

    rec = Run(num_envs)
    env = make_sb3_vec_env(task, num_envs, **options)
    env.seed(9)
    rng = np.random.default_rng(13)
    rec.reset(env.reset())
    for _ in range(steps):
        obs, reward, dones, infos = env.step(rng.uniform(-1.2, 1.2, size=(num_envs, 2)))
        rec.step(obs, reward, (dones,), infos)
    env.close()
    return rec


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

ZNVER1 = {
    "deploy-const-gust-short": "6f8c23dc22e87c5ccd56dea7ce304ca62c84986c45cf389eae8cdb22dc3dc049",
    "deploy-constant": "898de0e817d87388666d95453c39667f878f902e758620e7db6cd90941e7d14e",
    "deploy-grounded": "29753b4a7ffea7aca0b20c9031ae245a248feb27f1779e135709c4fdcfb5f074",
    "deploy-random": "e2c7d2552e78f7e5f7daac125cd77e740617a7040fd06b733fd18fbb9cf74803",
    "deploy-random-gusts": "4f9c96d314b06f830675700c5b4700f51be05f8a6be2e61addeedfef72f9d403",
    "deploy-sb3-gusts": "94ff19fb7dae0dcfe20b05478ef39a873e9c657a7dfb330618a47b08e4a15c75",
    "deploy-success": "419478571b1efb627838ffe103eeb8fd5a2306fe85209cc95ec0faa7843f458f",
    "deploy-vec-constant": "a7ea8daa9e27184c57180e12a87b37f30a778cc89f79fec711c4e1c1df1db5f8",
    "deploy-vec-random-gusts": "a6f394a0f5f2c747f33fede5c32175d9595bce0b3662b79bd1c90a75bdc9e6e4",
    "deploy-vec40-random-gusts": "bc6d5d4f9e7821da3bfec58a6ea9c8fbdef2ec0885180d62df9543809bbb0374",
    "retrieve-break-gusts": "98f99a0d7c75f5ddcd4c2cbd2bc1b957c9ae274ef0e524c91932439e44c526d2",
    "retrieve-const-gust-short": "4a29ca129288672688d723fb557a0ad6a2d20acd14fd16c257df600c53a6ccb8",
    "retrieve-constant": "7fcc60a2ce8df3a884aec9a74cbafd02eee4198912b6dac8e3f5b630631c4b00",
    "retrieve-random": "7b3be94994735320aec327476220d748ec5fb23349ef251e101520ab1c62de3f",
    "retrieve-random-gusts": "6f7741f7a1435fe9901e7ce8d8e92b6faf9ad2a29e1602ec0847d615cc39bbe2",
    "retrieve-sb3": "6deeb21c3014c7267460a65c1c8657ad7a6d0ba56cdf9be720dfca2712c5043e",
    "retrieve-success": "d33822344dbfcf1a67e54588d3307416940a582ba9fe59784497923aa775d731",
    "retrieve-vec-const-gusts": "ce6f68447f00679ea1aa20d8234e0f0cc033008fae545ea31ab828ed6e7fff9c",
    "retrieve-vec-random": "3e39cb79cc33aca1a2f6840071b0f6c9964594e1a68ae33d7a869716e23dc01d",
}


GOLDEN: dict[str, dict[str, str]] = {
    "znver1/x86_64/numpy 2.4.6/numba 0.68.1": ZNVER1,
}
"""sha256 of each case's run, a table per platform (:func:`platform_key`)."""

TOLERANCE = {"obs": 1e-6, "reward": 1e-9, "altitude_m": 1e-9, "tension_ratio_peak": 1e-9}
"""Largest difference from the reference allowed, relative to the quantity's scale in the case
(:func:`_scale`); flags exactly. Measured under :data:`EMULATION` (see the module's docstring):
at most 4.8e-12 for the float64 quantities (margin 200x), 2.2e-8 for the float32 observations
(one ulp; 1e-6 is ~8 ulps, margin 45x)."""

EMULATION = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}
"""Another CPU's rounding on this one: glibc's libm without its FMA/AVX2 variants (exp, log,
pow, sin, cos, atan2 then differ in the last bit), for the kernels and numpy alike. A
different ``NUMBA_CACHE_DIR`` is not needed (the kernels' code is the same; libm is resolved
when they load), but harmless. Off glibc on x86-64 it emulates nothing (``--measure`` then
prints zeros)."""

RECORDED_ENVS = {"deploy-vec40-random-gusts": (0, 15, 16, 31, 32, 39)}
"""The envs a case's reference keeps where not all (the 40 envs' case: the first and last row
of each block of 16 systems the threaded kernel steps; its digest covers all 40). The 40
would make 300 kB of the file's 427 kB."""


@functools.cache
def run(name: str) -> Run:
    """The case's run (once per process: both tests use it)."""
    return fresh_run(name)


def fresh_run(name: str) -> Run:
    how, target, kind, options = CASES[name]
    if how == "single":
        return single_run(target, kind, **options)
    if how == "vector":
        return vector_run(target, kind, **options)
    return sb3_run(target, **options)


def digest(name: str) -> str:
    return run(name).digest


def record(name: str) -> dict[str, np.ndarray]:
    """The case's compact record, as its reference keeps it."""
    return run(name).record(RECORDED_ENVS.get(name))


def load_reference(name: str, path: Path = REFERENCE) -> dict[str, np.ndarray]:
    """The committed record of one case."""
    with np.load(path) as data:
        return {key: data[f"{name}/{key}"] for key in FIELDS}


def write_reference(names: Iterable[str], path: Path = REFERENCE) -> None:
    """Save the records of these cases, the other cases' kept from the file, as an ``.npz``
    (compressed) with its members' dates fixed: the same records make the same bytes."""
    names = set(names)
    kept = {n: load_reference(n, path) for n in CASES if n not in names and path.exists()}
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for n in sorted(CASES):
            for key, a in (record(n) if n in names else kept[n]).items():
                info = zipfile.ZipInfo(f"{n}/{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                with zf.open(info, "w") as fh:
                    np.lib.format.write_array(fh, np.ascontiguousarray(a), allow_pickle=False)


def _scale(field: str, reference: np.ndarray) -> np.ndarray:
    """The quantity's scale in the case: the largest |value| of the reference (of each
    observation component apart), 1 where that is 0 (there: an absolute difference)."""
    axes = (0, 1) if field == "obs" else None
    with np.errstate(invalid="ignore"):
        scale = np.nanmax(np.abs(reference.astype(np.float64)), axis=axes, initial=0.0)
    return np.where(scale > 0.0, scale, 1.0)


def _deviation(field: str, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Per row, the largest |a - b| / scale of a float field, or the number of differing
    entries of a flag field (inf where NaNs differ); None where the shapes differ."""
    if a.shape != b.shape:
        return None
    rows = a.shape[0]
    if field not in FLOATS:
        return np.sum((a != b).reshape(rows, -1), axis=1).astype(np.float64)
    a, b = a.astype(np.float64), b.astype(np.float64)
    with np.errstate(invalid="ignore"):
        d = np.abs(a - b) / _scale(field, b)
    d = np.where(np.isnan(a) & np.isnan(b), 0.0, d)
    d = np.where(np.isnan(a) != np.isnan(b), np.inf, d)
    return d.reshape(rows, -1).max(axis=1, initial=0.0)


def differences(record: dict, reference: dict) -> dict[str, float]:
    """Per float field, the largest |record - reference| / scale (:func:`_scale`); per flag
    field, the number of entries that differ; inf where the shapes or NaNs differ."""
    out = {}
    for field in FIELDS:
        d = _deviation(field, record[field], reference[field])
        out[field] = np.inf if d is None else float(d.max(initial=0.0))
    return out


def compare(record: dict, reference: dict, tolerance: dict | None = None) -> list[str]:
    """What differs beyond :data:`TOLERANCE` (empty: the run matches the reference).

    Flags (and which rows are resets) must match exactly. Rounding moves the quantities that
    decide an event (tension ratio, altitude) by ~1e-12 of their scale, so a flag can flip
    between CPUs only where the reference's quantity lies that close to its threshold; the
    ``--write`` run checks the new reference under :data:`EMULATION` and reports any flip. A
    case whose event flips there is to be moved off its threshold (another seed, option or
    step count), not given a tolerance: after a flip the episode resets at another step and
    nothing after it compares.
    """
    tolerance = TOLERANCE if tolerance is None else tolerance
    problems = []
    for field in FIELDS:
        d = _deviation(field, record[field], reference[field])
        limit = tolerance.get(field, 0.0)
        if d is None:
            shapes = f"{record[field].shape} vs {reference[field].shape}"
            problems.append(f"{field}: shape {shapes}")
        elif (d > limit).any():
            first = int(np.flatnonzero(d > limit)[0])
            problems.append(f"{field}: {d.max():.3g} > {limit:.3g} (first at row {first})")
    return problems


@pytest.mark.slow  # 19 whole seeded episodes, ~1.5 min cold: run by CI's slow group
@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episodes_hash_as_recorded(name: str) -> None:
    table = GOLDEN.get(platform_key())
    if table is not None:
        assert digest(name) == table[name], f"{name}: the episodes changed"
    else:  # no digests for this platform: it reproduces its own bits
        assert fresh_run(name).digest == digest(name), f"{name}: not reproducible here"


@pytest.mark.slow  # the same runs (made once per process)
@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episodes_match_the_reference(name: str) -> None:
    problems = compare(record(name), load_reference(name))
    assert not problems, f"{name} differs from the reference: " + "; ".join(problems)


def test_the_reference_holds_every_case() -> None:
    assert REFERENCE.stat().st_size < 1_000_000
    for name in CASES:
        ref = load_reference(name)
        rows, n = ref["reward"].shape
        assert ref["reset"].shape == (rows,) and ref["reset"][0], name
        assert ref["obs"].shape[:2] == (rows, n), name
        assert all(ref[key].shape == (rows, n) for key in FIELDS[2:]), name
        if name in RECORDED_ENVS:
            assert n == len(RECORDED_ENVS[name]), name


def test_compare_passes_rounding_and_fails_a_change() -> None:
    """The comparison itself, on a committed record and altered copies of it."""
    ref = load_reference("deploy-vec-random-gusts")
    assert compare(ref, ref) == []

    def altered(field: str, change) -> dict[str, np.ndarray]:
        out = {key: a.copy() for key, a in ref.items()}
        out[field] = change(out[field])
        return out

    row = 40  # a step (not a reset): every field is set
    assert not ref["reset"][row]
    scale = np.nanmax(np.abs(ref["altitude_m"]))
    rounding = altered("altitude_m", lambda a: a + 5e-11 * scale)  # 10x the largest measured
    assert compare(rounding, ref) == []
    ulp = altered("obs", lambda a: np.nextafter(a, np.float32(np.inf)))  # one float32 ulp
    assert compare(ulp, ref) == []

    def at_row(value):
        def change(a):
            a[row] = value(a[row])
            return a

        return change

    physics = altered("altitude_m", at_row(lambda a: a * (1 + 1e-7)))  # 7 mm in 70 km
    assert compare(physics, ref) == [
        f"altitude_m: {differences(physics, ref)['altitude_m']:.3g} > 1e-09 (first at row {row})"
    ]
    assert compare(altered("obs", at_row(lambda a: a * np.float32(1 + 1e-5))), ref)
    assert compare(altered("reward", at_row(lambda a: a + 1e-6)), ref)
    assert compare(altered("broken", at_row(lambda a: ~a)), ref)
    assert compare(altered("tension_ratio_peak", at_row(lambda a: a * np.nan)), ref)
    assert compare(altered("terminated", lambda a: a[:-1]), ref) == [
        f"terminated: shape {ref['terminated'][:-1].shape} vs {ref['terminated'].shape}"
    ]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="cases (default: all)")
    parser.add_argument(
        "--write",
        action="store_true",
        help=f"write the reference ({REFERENCE.name}) too, and check it under another rounding",
    )
    parser.add_argument(
        "--measure", action="store_true", help="print the differences from the reference"
    )
    args = parser.parse_args(argv)
    names = args.names or sorted(CASES)
    if args.measure:
        return measure(names)
    key = platform_key()
    print(f"# {key!r}: a table of GOLDEN")
    print(f"{re.sub(r'[^A-Z0-9]+', '_', key.split('/')[0].upper())} = {{")
    for n in names:
        print(f'    "{n}": "{digest(n)}",', flush=True)
    print("}")
    if not args.write:
        return 0
    write_reference(names)
    print(f"# wrote {REFERENCE} ({REFERENCE.stat().st_size} bytes); checking it under", EMULATION)
    env = {**os.environ, **EMULATION}
    return subprocess.run([sys.executable, __file__, "--measure", *names], env=env).returncode


def measure(names: list[str]) -> int:
    """Print each case's :func:`differences` from the reference and the largest of each over
    its tolerance; 1 if any exceeds it."""
    print(f"# {platform_key()} {EMULATION if _emulated() else ''} against {REFERENCE.name}")
    worst = dict.fromkeys(FIELDS, 0.0)
    for n in names:
        d = differences(record(n), load_reference(n))
        worst = {k: max(worst[k], d[k]) for k in FIELDS}
        print(n, " ".join(f"{k}={v:.3g}" for k, v in d.items()), flush=True)
    ratios = {k: worst[k] / TOLERANCE[k] if k in TOLERANCE else worst[k] for k in FIELDS}
    print("# largest / tolerance (flags: entries that differ):")
    print("#", " ".join(f"{k}={v:.3g}" for k, v in ratios.items()))
    if not any(worst.values()):
        print("# no difference at all (identical rounding, or an emulation that did nothing)")
    return int(any(v > 1.0 if k in TOLERANCE else v > 0 for k, v in ratios.items()))


def _emulated() -> bool:
    return all(os.environ.get(k) == v for k, v in EMULATION.items())


if __name__ == "__main__":  # the digest table of this platform (for regenerating GOLDEN)
    sys.exit(main(sys.argv[1:]))
