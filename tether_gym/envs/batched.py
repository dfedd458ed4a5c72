"""What the batched faces share (the Gymnasium vector env and the SB3 adapter): one task's
systems as sub-environments, their generators and seeds, their frames and attributes, and the
guard that makes a step or a reset atomic under Ctrl-C (:class:`DeferredInterrupt`)."""

from __future__ import annotations

import functools
import signal
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from tether_gym.tasks.observation import observation_bounds
from tether_gym.tasks.runtime import TetherTask

# The C module under ``signal``, on purpose: the same functions without signal.py's enum
# conversions (a failed Handlers(...) lookup per callable handler), which cost ~15 us per guarded
# call (its three calls); measured, the public module made a 1-env vector step ~20 % slower
# (125 -> 152 us) and a 16-env one ~10 %. Same handlers, same semantics otherwise.
try:
    import _signal
except ImportError:  # pragma: no cover (an interpreter without it)
    _signal = signal
_SIGINT = int(signal.SIGINT)


MAX_NUM_ENVS = 2**16
"""The most sub-environments a batched env takes (65,536 use about 0.4 GB): a larger
``num_envs`` is a clear ValueError rather than a MemoryError from deep inside numpy."""


def check_num_envs(num_envs) -> int:
    """``num_envs`` as an int, or a TypeError (not an integer; a bool, which would make one
    env) or ValueError (outside [1, MAX_NUM_ENVS]) naming it and the accepted range."""
    if isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer)):
        raise TypeError(
            f"num_envs must be an int in [1, {MAX_NUM_ENVS}], got {num_envs!r} "
            f"({type(num_envs).__name__})"
        )
    if not 1 <= num_envs <= MAX_NUM_ENVS:
        raise ValueError(f"num_envs must be in [1, {MAX_NUM_ENVS}], got {num_envs}")
    return int(num_envs)


def check_seed(seed, name: str = "seed") -> int | None:
    """One seed as Gymnasium takes it: None or a Python int >= 0 (a numpy integer is
    converted; a bool, a float or a generator is a TypeError, a negative int a ValueError)."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name} must be None or an int >= 0, got {seed!r} ({type(seed).__name__})")
    if seed < 0:
        raise ValueError(f"{name} must be None or an int >= 0, got {seed}")
    return int(seed)


def seeds_of(seed, n: int) -> list[int | None]:
    """The sub-environments' seeds from a ``reset(seed=...)``: None (each continues its
    generator), an int s >= 0 (sub-environment i gets s + i, as ``SyncVectorEnv``) or a
    sequence of ``n`` ints >= 0 or None. Anything else is a TypeError/ValueError naming
    ``seed`` and what it accepts."""
    accepted = f"None, an int >= 0 or a sequence of {n} ints >= 0 or None (one per sub-env)"
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"seed must be {accepted}; got {seed}")
        return [int(seed) + i for i in range(n)]
    is_sequence = isinstance(seed, Sequence) and not isinstance(seed, (str, bytes))
    if isinstance(seed, np.ndarray) and seed.ndim != 1:
        raise TypeError(f"seed must be {accepted}; got an array of shape {seed.shape}")
    if not (is_sequence or isinstance(seed, np.ndarray)):
        raise TypeError(f"seed must be {accepted}; got {seed!r} ({type(seed).__name__})")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be {accepted}; got a sequence of {len(seeds)}")
    return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]


class DeferredInterrupt(KeyboardInterrupt):
    """A Ctrl-C (SIGINT) that came during a batched env's step or reset, raised when that call
    had finished: the env is at the complete post-call state (autoreset rows and masks
    included) and continues exactly as if it had not been interrupted. ``result`` is the
    call's return value (None where the call itself raised; that exception is the
    ``__context__``).

    Only in the main thread and only while SIGINT has Python's default handler
    (``signal.default_int_handler``): a program with its own SIGINT handler keeps it, and a
    Ctrl-C then lands wherever that handler acts.
    """

    def __init__(self, result: Any = None) -> None:
        super().__init__()
        self.result = result


_F = TypeVar("_F", bound=Callable[..., Any])


def defer_sigint(method: _F) -> _F:
    """Run ``method`` with a SIGINT deferred to its end (see :class:`DeferredInterrupt`).

    A KeyboardInterrupt between the compiled step's return and the autoreset would leave some
    rows stepped and not reset, matching neither the state before the step nor after it. The
    guard swaps the handler twice per call (about 1.5 us in all) and copies nothing. Nested
    guarded calls find the recording handler installed and leave it alone.
    """

    @functools.wraps(method)
    def guarded(*args: Any, **kwargs: Any) -> Any:
        if (
            _signal.getsignal(_SIGINT) is not signal.default_int_handler
            or threading.current_thread() is not threading.main_thread()
        ):
            return method(*args, **kwargs)
        caught: list[int] = []
        # signal() runs pending handlers first: a SIGINT before this line is a plain
        # KeyboardInterrupt at the pre-call state; from here on it is recorded.
        previous = _signal.signal(_SIGINT, lambda signum, frame: caught.append(signum))
        result = None
        try:
            result = method(*args, **kwargs)
        finally:
            # A SIGINT whose handler is still pending runs the recording handler here.
            _signal.signal(_SIGINT, previous)
            if caught:
                raise DeferredInterrupt(result)
        return result

    return guarded  # type: ignore[return-value]


class BatchedBase:
    """Shared state of the batched faces: the task, the sub-environments' generators and
    spaces, their frames, and the per-sub-environment attribute access of ``call``/``get_attr``
    /``set_attr`` (Gymnasium) and ``env_method``/``get_attr``/``set_attr`` (SB3).

    The sub-environments are rows of one simulator, not objects: per sub-environment there are
    its generator ``np_random`` (and ``np_random_seed``), its single ``observation_space`` and
    ``action_space`` and its frame ``render()``; any other attribute is the batched env's own,
    the same for every sub-environment (``render_mode``, ``metadata``, ``spec``, ``task``...).
    """

    task_name: str | None = None
    render_mode: str | None = None

    def _init_batched(self, num_envs: int, render_mode: str | None, options: dict) -> int:
        """Validate the arguments and build the task; returns ``num_envs`` as an int."""
        num_envs = check_num_envs(num_envs)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        self.render_mode = render_mode
        options = dict(options)
        if self.task_name is None:  # the generic class: the task option
            task = options.pop("task", "deploy")
        elif "task" in options:
            raise TypeError(
                f"{type(self).__name__} got multiple values for 'task' (it is the "
                f"{self.task_name!r} task's; use TetherVectorEnv(n, task=...) for another)"
            )
        else:
            task = self.task_name
        self.task = TetherTask(num_envs, task=task, **options)
        self.task_name = self.task.spec.name
        tc = self.task.config
        low, high = observation_bounds(
            self.task.n_links, tc.observe_wind_percentile, tc.observe_goal, tc.observe_forecast_h
        )
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.max_episode_steps = self.task.config.max_episode_steps
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._rng_seeds: list[int | None] = [None] * num_envs
        self._throwaway = np.random.default_rng(0)
        self._renderer = None
        return num_envs

    def _reset_systems(self, index, seeds, options) -> None:
        for i, s in zip(index, seeds, strict=True):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], self._rng_seeds[i] = seeding.np_random(s)
        self.task.reset(index, [self._rngs[i] for i in index], options)

    def _step_rngs(self, skip: np.ndarray) -> list[np.random.Generator]:
        # Systems about to be reset must not consume their generator in the discarded step.
        return [self._throwaway if skip[i] else self._rngs[i] for i in range(len(self._rngs))]

    # ------------------------------------------------------------------ frames
    def _frames(self, index) -> list:
        """The rgb_array frames of the sub-environments at ``index`` (None without that
        render mode)."""
        if self.render_mode != "rgb_array":
            return [None for _ in index]
        if not self.task.started:
            raise RuntimeError("call reset() before render(): there is no state to draw yet")
        if self._renderer is None:
            from tether_gym.envs.render import Renderer

            self._renderer = Renderer()
        t = self.task
        diag = t.last_diag
        q_limit = t.config.dynamic_pressure_limit_pa
        scale = t.sim.cfg.balloon.design_radius_m
        winds = [t.sim.wind_profile(int(t.wind_index[i])) for i in index]
        return [
            self._renderer.frame(diag, i, wind, q_limit, float(t.helium0[i]), scale)
            for i, wind in zip(index, winds, strict=True)
        ]

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ sub-environment access
    def _sub_attr(self, name: str, index) -> list:
        if name == "np_random":
            return [self._rngs[i] for i in index]
        if name == "np_random_seed":
            return [self._rng_seeds[i] for i in index]
        if name == "observation_space":
            return [self.single_observation_space for _ in index]
        if name == "action_space":
            return [self.single_action_space for _ in index]
        value = getattr(self, name)  # AttributeError as a missing attribute of a sub-env
        return [value for _ in index]

    def _sub_call(self, name: str, index, args: tuple, kwargs: dict) -> list:
        if name == "render":
            return self._frames(index)
        if name in ("get_wrapper_attr", "has_wrapper_attr", "set_wrapper_attr"):
            attr, *rest = args
            if name == "get_wrapper_attr":
                return self._sub_attr(attr, index)
            if name == "has_wrapper_attr":
                return [self._has_sub_attr(attr) for _ in index]
            self._sub_set(attr, list(index), rest[0])
            return [None for _ in index]
        values = self._sub_attr(name, index)
        if values and callable(values[0]):
            raise AttributeError(
                f"{name!r} is a method of the batched environment {type(self).__name__}, not of "
                "one sub-environment (they are rows of one simulator); call it on the batched "
                "environment. Per sub-environment: render, get_wrapper_attr, has_wrapper_attr, "
                "set_wrapper_attr and the attributes np_random, np_random_seed, "
                "observation_space, action_space."
            )
        return values

    def _has_sub_attr(self, name: str) -> bool:
        return name in ("np_random", "np_random_seed") or hasattr(self, name)

    def _sub_set(self, name: str, index, value) -> None:
        if name == "np_random":
            for i in index:
                self._rngs[i] = value
                self._rng_seeds[i] = -1  # as gymnasium.Env's setter: the seed is unknown
            return
        if len(index) != self.num_envs and not (
            hasattr(self, name) and getattr(self, name) is value
        ):
            raise ValueError(
                f"{name!r} is shared by the sub-environments of {type(self).__name__} (rows of "
                "one simulator): set it for all of them at once, to one value"
            )
        setattr(self, name, value)
