"""Ctrl-C during a batched step: the env is left at a whole step and goes on bit-identically.

A child process (this file run as a script) steps a 64-env vector env with seeded random
actions while the parent sends it real SIGINTs at random moments, one at a time. At each
KeyboardInterrupt the child checks that the hash of the env's full internal state is that of
a reference env (built alike, never interrupted) after the steps it had completed (k) or one
more (k + 1), carries on from there with the right actions, and at the end checks the final
hash (and that every DeferredInterrupt carried its step's outputs). Without the guard
(``tether_gym.envs.batched.defer_sigint``) a SIGINT during the compiled step surfaces before
the due rows are reset: a state of neither.

Episodes are staggered (a masked reset of a few rows after each early step) so that every step
ends some episodes and autoresets others: every step is one an interrupt could tear.
"""

from __future__ import annotations

import hashlib
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

N_ENVS = 64
OPTIONS = {"gusts": True, "max_episode_s": 200.0}  # 20 steps of 10 s
EPISODE_STEPS = 20
SEED = 11
MAX_STEPS = 2000  # a cap: the interrupted run stops TAIL steps after the last SIGINT
TAIL = 2 * EPISODE_STEPS  # steps after the last SIGINT: the run goes on bit-identically
SIGNALS = 8
MAX_DELAY_S = 0.05  # a SIGINT at a random moment up to this long after the child's last line
TIMEOUT_S = 600.0  # a cold numba cache compiles for minutes; a warm run takes seconds
TASK_ARRAYS = ("_y", "_aux", "_carry", "_ep", "_info", "_obs", "_gust", "_widx", "_diag")


# --------------------------------------------------------------------------- the child


def _make(mode: str):
    """The env (``"vector"``: gym.make_vec's native vector env; ``"sb3"``: the SB3 adapter)
    and its unwrapped batched env, reset and staggered: row i's episode starts after prelude
    step i % period (an episode and, with next-step autoreset, its reset step), so a few rows
    end at every later step."""
    period = EPISODE_STEPS + 1 if mode == "vector" else EPISODE_STEPS
    rng = np.random.default_rng(SEED)
    prelude = rng.uniform(-1.0, 1.0, (period - 1, N_ENVS, 2)).astype(np.float32)
    rows = np.arange(N_ENVS) % period
    if mode == "vector":
        import gymnasium as gym

        import tether_gym  # noqa: F401  (registers the environments)

        env = gym.make_vec(
            "tether_gym/Deploy-v2", N_ENVS, vectorization_mode="vector_entry_point", **OPTIONS
        )
        base = env.unwrapped
        env.reset(seed=SEED)
        for j, a in enumerate(prelude):
            env.step(a)
            env.reset(options={"reset_mask": rows == j})
    else:
        from tether_gym.envs import make_sb3_vec_env

        env = make_sb3_vec_env("deploy", N_ENVS, **OPTIONS)
        base = env
        env.seed(SEED)
        env.reset()
        for j, a in enumerate(prelude):
            env.step(a)
            idx = np.flatnonzero(rows == j)  # SB3 has no masked reset: the adapter's own
            base._reset_systems(idx, [None] * idx.size, None)
    return env, base


def _state_digest(base) -> str:
    """A hash of everything the batched env's future depends on."""
    t = base.task
    h = hashlib.blake2b()
    for name in TASK_ARRAYS:
        h.update(name.encode())
        h.update(np.ascontiguousarray(getattr(t, name)).tobytes())
    h.update(repr(list(t._wind_rows.items())).encode())  # the wind bank's LRU order
    if hasattr(base, "_autoreset"):
        h.update(base._autoreset.tobytes())
    for r in [*base._rngs, base._throwaway]:
        h.update(repr(r.bit_generator.state).encode())
    return h.hexdigest()


def _output_digest(result) -> str:
    """A hash of a step's array outputs (obs, rewards, flags; not the info)."""
    h = hashlib.blake2b()
    for part in result:
        if isinstance(part, np.ndarray):
            h.update(np.ascontiguousarray(part).tobytes())
    return h.hexdigest()


def _child(mode: str) -> None:
    from tether_gym.envs import DeferredInterrupt

    actions = np.random.default_rng(SEED + 1).uniform(-1.0, 1.0, (MAX_STEPS, N_ENVS, 2))
    actions = actions.astype(np.float32)
    ref_env, ref_base = _make(mode)
    env, base = _make(mode)
    ref, ref_out = [_state_digest(ref_base)], [""]  # after k steps; step k's outputs
    ending = 0  # reference steps that end some episode (all of them: staggered)

    def reference(k: int) -> str:
        """The reference's state digest after k steps (an uninterrupted env, stepped on
        demand: only in the SIGINT handler below and at the end, where no SIGINT comes)."""
        nonlocal ending
        while len(ref) <= k:
            out = ref_env.step(actions[len(ref) - 1])
            ref_out.append(_output_digest(out))
            ref.append(_state_digest(ref_base))
            ending += bool(np.any(out[2] | out[3]) if mode == "vector" else np.any(out[2]))
        return ref[k]

    if _state_digest(base) != reference(0):
        print("BAD a second env built alike starts elsewhere", flush=True)
        sys.exit(3)
    k = caught = deferred = 0
    stop = MAX_STEPS
    line: str | None = "ready"
    while True:
        try:
            if line is not None:
                # The parent sends one SIGINT after reading each line: it may land anywhere
                # after the write, here in the try (the line is cleared before).
                text, line = line, None
                print(text, flush=True)
            while k < stop:
                env.step(actions[k])
                k += 1
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # a late SIGINT is not an error
            break
        except KeyboardInterrupt as exc:
            # The parent sends no SIGINT until this handler's line: none lands in here.
            before, h = k, _state_digest(base)
            if h == reference(k):
                pass
            elif k < MAX_STEPS and h == reference(k + 1):
                k += 1
            else:
                print(f"BAD interrupt {caught + 1} after {k} steps: the state is neither the")
                print(f"BAD reference's after step {k} nor after step {k + 1}", flush=True)
                sys.exit(3)
            if isinstance(exc, DeferredInterrupt):  # raised at the end of a whole step
                deferred += 1
                if (
                    exc.result is None
                    or k != before + 1
                    or _output_digest(exc.result) != ref_out[k]
                ):
                    print(f"BAD interrupt {caught + 1}: no whole step {k}'s result", flush=True)
                    sys.exit(3)
            caught += 1
            if caught == SIGNALS:
                stop = min(MAX_STEPS, k + TAIL)
            line = f"caught {caught} {type(exc).__name__} {before} {k}"
    if _state_digest(base) != reference(k):
        print(f"BAD final state after {k} steps differs from the reference's", flush=True)
        sys.exit(3)
    print(f"done {caught} {deferred} {k} {ending}", flush=True)


# --------------------------------------------------------------------------- the parent


def _pythonpath() -> str:
    import tether_gym

    root = str(Path(tether_gym.__file__).resolve().parents[1])  # the package under test
    return os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)


def _interrupt_child(mode: str, seed: int) -> list[str]:
    """Run the child, send it SIGNALS SIGINTs (each at a random moment after its previous
    line), and return its output lines; fails on a child error or a timeout."""
    proc = subprocess.Popen(
        [sys.executable, str(Path(__file__).resolve()), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONPATH": _pythonpath()},
    )
    lines: queue.Queue[str | None] = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line.rstrip("\n"))
        lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    rng = np.random.default_rng(seed)
    deadline = time.monotonic() + TIMEOUT_S
    out: list[str] = []
    sent = 0
    try:
        while True:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                pytest.fail(f"child timed out after {TIMEOUT_S} s:\n" + "\n".join(out[-30:]))
            if line is None:
                break
            out.append(line)
            if line.startswith(("ready", "caught")) and sent < SIGNALS:
                time.sleep(rng.uniform(0.0, MAX_DELAY_S))
                try:
                    os.kill(proc.pid, signal.SIGINT)
                except ProcessLookupError:  # the child died: its output says why
                    continue
                sent += 1
        rc = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert rc == 0, f"child exited with {rc}:\n" + "\n".join(out[-30:])
    return out


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals (os.kill with SIGINT)")
@pytest.mark.parametrize(
    "mode",
    [
        "vector",
        # The child imports stable-baselines3 and so torch: ~15 s, run by CI's slow group.
        pytest.param("sb3", marks=pytest.mark.slow),
    ],
)
def test_sigint_during_steps_leaves_a_whole_step_and_the_run_continues(mode):
    out = _interrupt_child(mode, seed=sum(map(ord, mode)))
    done = [line for line in out if line.startswith("done")]
    assert done, "\n".join(out[-30:])
    caught, deferred, steps, ending = (int(v) for v in done[-1].split()[1:5])
    assert ending == steps, f"only {ending} of {steps} reference steps end an episode"
    assert caught == SIGNALS, f"{caught} of {SIGNALS} SIGINTs caught:\n" + "\n".join(out)
    # Nearly all the child's time is inside steps: some SIGINTs must have been deferred there.
    assert deferred >= 1, "no SIGINT landed in a step:\n" + "\n".join(out)
    assert steps > TAIL, steps


# --------------------------------------------------------------------------- in-process

SHORT = {"gusts": True, "max_episode_s": 20.0}  # episodes of 2 steps: autoresets every third


@pytest.fixture
def default_sigint():
    """Skip unless SIGINT has Python's default handler here (the guard acts only then); a
    plain KeyboardInterrupt from these tests would end the pytest session."""
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        pytest.skip("SIGINT has a non-default handler in this process")
    yield
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "handler not restored"


def _sigint_after(obj, name: str, monkeypatch) -> None:
    """Make ``obj.name`` raise a real SIGINT after it returns (in the middle of the caller)."""
    original = getattr(obj, name)

    def then_sigint(*args, **kwargs):
        out = original(*args, **kwargs)
        signal.raise_signal(signal.SIGINT)  # the handler runs at once, here
        return out

    monkeypatch.setattr(obj, name, then_sigint)


def _deferred(call, *args):
    """The DeferredInterrupt that ``call(*args)`` raises; a failure (never a KeyboardInterrupt
    out of the test) where it raises a plain one or none."""
    from tether_gym.envs import DeferredInterrupt

    try:
        call(*args)
    except DeferredInterrupt as exc:
        return exc
    except KeyboardInterrupt:
        pytest.fail("a plain KeyboardInterrupt from inside the call")
    pytest.fail("the SIGINT was lost")


def _pair(mode: str):
    from tether_gym.envs import make_sb3_vec_env
    from tether_gym.envs.vector import DeployVectorEnv

    if mode == "vector":
        envs = [DeployVectorEnv(4, **SHORT) for _ in range(2)]
        for e in envs:
            e.reset(seed=3)
    else:
        envs = [make_sb3_vec_env("deploy", 4, **SHORT) for _ in range(2)]
        for e in envs:
            e.seed(3)
            e.reset()
    return envs


@pytest.mark.parametrize("mode", ["vector", "sb3"])
def test_a_sigint_inside_a_step_is_raised_at_its_end_with_its_result(
    mode, default_sigint, monkeypatch
):
    env, twin = _pair(mode)
    rng = np.random.default_rng(0)
    for k in range(3):  # the third step autoresets (next-step) / the second resets (SB3)
        a = rng.uniform(-1.0, 1.0, (4, 2)).astype(np.float32)
        expected = twin.step(a)
        with monkeypatch.context() as m:
            _sigint_after(env.task, "step", m)  # after the kernel, before the resets
            result = _deferred(env.step, a).result
        assert _output_digest(result) == _output_digest(expected), f"step {k}: result"
        assert _state_digest(env) == _state_digest(twin), f"step {k}: state"
    a = np.zeros((4, 2), np.float32)
    assert _output_digest(env.step(a)) == _output_digest(twin.step(a)), "after the SIGINTs"


def test_a_sigint_inside_a_reset_is_raised_at_its_end(default_sigint, monkeypatch):
    env, twin = _pair("vector")
    expected = twin.reset(seed=5)
    _sigint_after(env.task, "reset", monkeypatch)
    result = _deferred(lambda: env.reset(seed=5)).result
    np.testing.assert_array_equal(result[0], expected[0])
    assert _state_digest(env) == _state_digest(twin)


def test_a_sigint_and_an_error_inside_a_step(default_sigint, monkeypatch):
    """The Ctrl-C wins (the error is its context) and the handler is restored."""
    env, _ = _pair("vector")
    calls: list[int] = []

    def fails(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            signal.raise_signal(signal.SIGINT)
        raise RuntimeError("boom")

    monkeypatch.setattr(env.task, "step", fails)
    exc = _deferred(env.step, np.zeros((4, 2), np.float32))
    assert exc.result is None
    assert isinstance(exc.__context__, RuntimeError)
    with pytest.raises(RuntimeError, match="boom"):  # no SIGINT: the error, handler restored
        env.step(np.zeros((4, 2), np.float32))


def test_a_program_s_own_sigint_handler_is_left_alone(default_sigint, monkeypatch):
    env, _ = _pair("vector")
    seen: list[str] = []

    def own(signum, frame):
        seen.append("handler")

    _sigint_after(env.task, "step", monkeypatch)
    previous = signal.signal(signal.SIGINT, own)
    try:
        env.step(np.zeros((4, 2), np.float32))  # no DeferredInterrupt: the program's handler
        assert seen == ["handler"]
        assert signal.getsignal(signal.SIGINT) is own
    finally:
        signal.signal(signal.SIGINT, previous)


def test_steps_in_another_thread_are_not_guarded_and_work():
    env, twin = _pair("vector")
    a = np.zeros((4, 2), np.float32)
    out: list = []
    t = threading.Thread(target=lambda: out.append(env.step(a)))  # signal() would refuse here
    t.start()
    t.join()
    assert _output_digest(out[0]) == _output_digest(twin.step(a))


if __name__ == "__main__":
    # Python's own handler, whatever the parent left: a child started from a background job of
    # a non-interactive shell (`cmd &` in a CI script) inherits SIGINT ignored, and Python then
    # keeps it ignored, so every SIGINT would be lost (the test is of the default handler).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    _child(sys.argv[1])
