"""Several Python threads, and forked children, may step large (threaded) batches.

numba's workqueue threading layer aborts the process (SIGABRT, no Python exception) when two
threads enter parallel kernels at once; the kernels' callers serialise on
``tether_gym.physics._threads.PARALLEL_LOCK``. The checks run in child processes, so that an
abort or a deadlock fails the test instead of taking pytest down.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tether_gym.physics import advance

pytestmark = pytest.mark.skipif(not advance.AVAILABLE, reason="numba not installed")

REPO = Path(__file__).resolve().parents[2]

_COMMON = """
import sys, threading
sys.path.insert(0, {repo!r})
import numpy as np
import gymnasium as gym
import tether_gym
from tether_gym.envs.vector import TetherVectorEnv
from tether_gym.physics import Simulator, SystemConfig
from tether_gym.physics import advance

B = 32
assert B >= advance.PARALLEL_MIN_BATCH
FAST = {{"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}}
STEPS = 6


def actions(seed):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, (B, 2)).astype(np.float32) for _ in range(STEPS)]


def run_env(make, seed):
    env = make()
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions(seed):
        obs, rew, term, trunc, _ = env.step(a)
        out += [obs, rew, term, trunc]
    env.close()
    return out


def run_sim(seed):
    sim = Simulator(SystemConfig.paper(wind_percentile=75.0), batch_size=B, backend="numba")
    state = sim.equilibrium(np.linspace(300.0, 20000.0, B))
    out = []
    for a in actions(seed):
        state, diag = sim.step(state, 2.0 * a[:, 0], 1e-4 * (a[:, 1] + 1.0))
        out += [state.psi, state.cable_length, diag.tensions]
    return out


JOBS = [
    lambda: run_env(lambda: TetherVectorEnv(num_envs=B, **FAST), 0),
    lambda: run_env(
        lambda: gym.make_vec(
            "tether_gym/Deploy-v2", num_envs=B, vectorization_mode="vector_entry_point", **FAST
        ),
        1,
    ),
    lambda: run_sim(2),
    lambda: run_sim(3),
]


def same(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
"""

_THREADS = """
serial = [job() for job in JOBS]  # also compiles (or loads) every kernel
for attempt in range(3):
    results = [None] * len(JOBS)
    start = threading.Barrier(len(JOBS))

    def worker(i):
        start.wait()
        results[i] = JOBS[i]()

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(len(JOBS))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i, (got, ref) in enumerate(zip(results, serial)):
        assert same(got, ref), f"attempt {attempt}: job {i} differs from the serial run"
print("ok")
"""


def _run(code: str, timeout: float = 300) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0 and proc.stdout.strip().endswith("ok"), (
        f"child exited with {proc.returncode} (-6 is numba's SIGABRT):\n"
        f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    )


def test_threads_stepping_threaded_batches_at_once_equal_serial_runs():
    """Two threads on vector envs of 32 (the fused env kernel) and two on Simulator.step with
    B = 32 (advance_batch), all at once: no abort, and the results of the serial runs."""
    _run(_COMMON.format(repo=str(REPO)) + _THREADS)


_FORK = """
import multiprocessing as mp

ctx = mp.get_context("fork")
serial = [job() for job in JOBS]  # the parent has stepped threaded batches before forking


def child(i, conn):
    conn.send(same(JOBS[i](), serial[i]))
    conn.close()


# Fork while another thread is inside the parallel kernels, holding the lock now and then:
# a child must not inherit a lock that nobody will release.
stop = threading.Event()


def busy():
    while not stop.is_set():
        JOBS[0]()


spinner = threading.Thread(target=busy)
spinner.start()
try:
    for i in list(range(len(JOBS))) * 2:
        parent_end, child_end = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=child, args=(i, child_end))
        proc.start()
        child_end.close()
        ok = parent_end.poll(120) and parent_end.recv()
        proc.join(30)
        if proc.is_alive():
            proc.kill()
        assert ok and proc.exitcode == 0, f"forked child {i}: {ok!r}, exit {proc.exitcode}"
finally:
    stop.set()
    spinner.join()
print("ok")
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_forked_children_step_threaded_batches_while_a_parent_thread_does():
    _run(_COMMON.format(repo=str(REPO)) + _FORK)


def test_every_parallel_kernel_is_one_whose_callers_take_the_lock():
    """A new ``parallel=True`` kernel needs its call wrapped in ``with PARALLEL_LOCK:`` (as
    ``advance.advance_batch`` and ``TetherTask.step`` do); then add it here."""
    from tether_gym.tasks import get_task, task_names
    from tether_gym.tasks import kernel as _kernel

    found = {
        f"{module.__name__}.{name}"
        for module in (advance, _kernel)
        for name, obj in vars(module).items()
        if getattr(obj, "targetoptions", {}).get("parallel")
    }
    # Each task's kernels (make_kernels): only step_parallel, which TetherTask.step locks.
    for name in task_names():
        for attr, obj in vars(get_task(name).kernels).items():
            if getattr(obj, "targetoptions", {}).get("parallel"):
                found.add(f"{name}.{attr}")
    assert found == {
        "tether_gym.physics.advance._advance_parallel",
        *(f"{name}.step_parallel" for name in task_names()),
    }
