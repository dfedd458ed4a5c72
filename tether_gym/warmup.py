"""Compile every kernel into the cache once, with a progress bar, so no later run waits.

    python -m tether_gym.warmup            # or: tether-warmup
    python -m tether_gym.warmup Deploy-v2  # only some environments

On an empty cache (a new machine, an update of the package or of numba) the first reset and
step of an environment compile its kernels: tens of seconds each with nothing to show but a
one-line notice. This command does all of it up front: for each environment its single
(serial) and batched (parallel) reset and step, then the physics simulator that the paper's
reproduction drives. A cached kernel loads in well under a second, so a second run is quick.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import TextIO

from tether_gym._numba_cache import notices_silenced
from tether_gym.physics.advance import PARALLEL_MIN_BATCH


def _env_ids() -> list[str]:
    import gymnasium as gym

    import tether_gym  # noqa: F401  (registers the environments)

    return sorted(k for k in gym.registry if k.startswith("tether_gym/"))


def _single(env_id: str) -> None:
    import gymnasium as gym

    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def _batched(env_id: str) -> None:
    import gymnasium as gym

    env = gym.make_vec(env_id, num_envs=PARALLEL_MIN_BATCH, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def _simulator() -> None:
    import numpy as np

    from tether_gym.paper.cases import paper_config
    from tether_gym.physics import Simulator, WindProfile

    for batch in (1, PARALLEL_MIN_BATCH):
        sim = Simulator(paper_config(), batch_size=batch)
        wind = sim.register_wind(WindProfile.summer_i(90.0))
        state = sim.equilibrium(np.full(batch, 1000.0), wind_index=np.full(batch, wind))
        sim.step(state, np.full(batch, 5.0), dt=10.0)


def targets(env_ids: Sequence[str] | None = None) -> list[tuple[str, Callable[[], None]]]:
    """What the warm-up compiles, in order: (label, call)."""
    known = _env_ids()
    chosen = known if not env_ids else [_resolve(e, known) for e in env_ids]
    out: list[tuple[str, Callable[[], None]]] = []
    for env_id in chosen:
        out.append((f"{env_id} (one environment)", lambda e=env_id: _single(e)))
        out.append((f"{env_id} (batched, parallel)", lambda e=env_id: _batched(e)))
    if not env_ids:
        out.append(("the physics simulator (the paper's reproduction)", _simulator))
    return out


def _resolve(name: str, known: list[str]) -> str:
    """``Deploy-v2`` or ``tether_gym/Deploy-v2`` (any case); a ValueError names the choices."""
    by_lower = {k.lower(): k for k in known} | {k.split("/", 1)[1].lower(): k for k in known}
    if name.lower() in by_lower:
        return by_lower[name.lower()]
    raise ValueError(f"unknown environment {name!r}; choose from {', '.join(known)}")


class _Bar:
    """One line on ``stream``, redrawn every second while a step runs (a terminal), or one
    line per finished step (a log file)."""

    def __init__(self, total: int, stream: TextIO) -> None:
        self.total, self.stream = total, stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.done, self.label, self.t0 = 0, "", time.perf_counter()
        self._stop = threading.Event()

    def _line(self) -> str:
        width = 20
        filled = round(width * self.done / self.total)
        bar = "#" * filled + "." * (width - filled)
        return (
            f"[{bar}] {self.done}/{self.total} {self.label} ({time.perf_counter() - self.t0:.0f} s)"
        )

    def _tick(self) -> None:
        while not self._stop.wait(1.0):
            self.stream.write("\r\033[K" + self._line())
            self.stream.flush()

    def start(self, label: str) -> None:
        self.label, self.t0 = label, time.perf_counter()
        if self.tty:
            self._stop.clear()
            self.stream.write("\r\033[K" + self._line())
            self.stream.flush()
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        else:
            print(
                f"warm-up {self.done + 1}/{self.total}: {label} ...", file=self.stream, flush=True
            )

    def finish(self) -> float:
        took = time.perf_counter() - self.t0
        self.done += 1
        if self.tty:
            self._stop.set()
            self._thread.join()
            self.stream.write("\r\033[K" + self._line() + ("\n" if self.done == self.total else ""))
        else:
            print(f"warm-up {self.done}/{self.total}: done in {took:.1f} s", file=self.stream)
        self.stream.flush()
        return took


def warm_up(env_ids: Sequence[str] | None = None, stream: TextIO | None = None) -> dict[str, float]:
    """Compile (or load from the cache) every kernel of ``env_ids`` (default: every registered
    environment, and the simulator); returns each step's wall time, s."""
    stream = sys.stderr if stream is None else stream
    todo = targets(env_ids)
    bar = _Bar(len(todo), stream)
    times: dict[str, float] = {}
    with notices_silenced():  # the bar says what is compiling
        for label, call in todo:
            bar.start(label)
            try:
                call()
            finally:
                times[label] = bar.finish()
    return times


def main(argv: list[str] | None = None) -> int:
    """The command line: ``python -m tether_gym.warmup [ENV_ID ...]``."""
    ap = argparse.ArgumentParser(
        prog="python -m tether_gym.warmup",
        description="Compile every kernel of tether_gym into the cache, with a progress bar.",
    )
    ap.add_argument("env_ids", nargs="*", help="environments (default: all, and the simulator)")
    args = ap.parse_args(argv)
    try:
        targets(args.env_ids)  # an unknown id is one line, before anything compiles
    except ValueError as err:
        ap.error(str(err))
    times = warm_up(args.env_ids)
    print(f"tether_gym: every kernel is compiled and cached ({sum(times.values()):.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
