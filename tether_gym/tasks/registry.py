"""The task registry: each task is one module and one registry line.

A task is a :class:`TaskSpec`: its name and Gymnasium id, its frozen config dataclass (a
:class:`tether_gym.envs.TaskConfig` subclass holding its own options), its start, its goal,
the potential of its progress term and its own reward terms as compiled (numba) functions,
its parameter, episode and info columns (declared once, as :class:`~tether_gym.layout.Layout`
s) and its docstring. :func:`register_task` makes it known to everything that takes a
task: ``gymnasium.make`` and ``gymnasium.make_vec`` (registered under ``spec.env_id``),
:func:`tether_gym.make_vec`, the SB3 adapter (``make_sb3_vec_env(name, ...)``) and the agents'
task check. See the README, "Writing a task", and :mod:`tether_gym.tasks.retrieve` (the
shortest built-in task).

The built-in tasks are registered lazily (their modules, which import numba, load when a task
is first used), so ``import tether_gym`` stays light.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from tether_gym.layout import Layout, col

__all__ = [
    "TaskSpec",
    "env_ids",
    "get_task",
    "register_builtin_envs",
    "register_task",
    "task_names",
]

GENERIC_ENTRY_POINT = "tether_gym.envs:TetherEnv"
GENERIC_VECTOR_ENTRY_POINT = "tether_gym.envs:TetherVectorEnv"


@dataclass(frozen=True)
class TaskSpec:
    """Everything that makes a task (see the module docstring and the README).

    Attributes:
        name: the task's name (``make_sb3_vec_env(name)``, ``TetherTask(task=name)``), an
            identifier in lower case.
        env_id: its Gymnasium id, ``"namespace/Name-vN"``.
        config: its frozen config dataclass, a subclass of
            :class:`tether_gym.envs.TaskConfig` (its own options as fields, checked in
            ``__post_init__`` after ``super().__post_init__()``).
        potential: compiled ``potential(tp, d, y, k, e) -> phi``, the fraction of the task
            done in [0, 1] (see :func:`tether_gym.tasks.kernel.make_kernels`).
        judge: compiled ``judge(tp, d, y, k, e, row) -> (goal, r_task)`` after each step.
        params: the task's parameter columns (a block after the common ones:
            ``_kernel.PARAMS.after(...)``), filled by ``param_values``.
        param_values: ``param_values(task) -> sequence of floats``, one per ``params`` column,
            from the :class:`~tether_gym.tasks.runtime.TetherTask` being built (its ``config``,
            ``sys_config``, ``full_length``...).
        episode: the task's episode bookkeeping rows (after ``_kernel.EPISODE``); zero at
            each reset unless ``on_reset`` sets them.
        info: the task's own info scalars, step-only (after ``_kernel.INFO``); a reset
            reports them as 0.
        rewards: the task's own reward terms, ``(name, term)`` pairs: compiled
            ``term(tp, d, y, k, e) -> float`` after each step (the state after it, as
            ``potential`` sees it), added to the common terms in this order and reported in
            ``info["reward_<name>"]`` (a column added to ``info`` here). A common term is
            switched off by its weight in ``reward_weights``.
        start_length: ``start_length(config, drum_capacity_m) -> m``, the cable deployed at
            the start (equilibrium there) unless ``initial_cable_length_m`` is given.
        default_episode_s: the time limit without ``max_episode_s``, s.
        initial_helium_min: the smallest ``initial_helium`` that has a starting state (the
            range's top is 2).
        goal: ``goal(task, b, wind_index, station_m) -> (goal_m, station_is_goal)``, system
            b's goal altitude at reset (and when a drifting wind changes its row) from its
            station altitude (the static equilibrium on the full cable in its mean wind, NaN
            if none); None: the target, or the station where the target is out of reach by
            more than ``target_band_m``.
        goal_follows_drift: whether ``goal`` is asked again when a drifting wind
            (``wind_drift``) moves a system to another wind (else only the station altitude
            is updated, the goal stays the reset's).
        on_reset: ``on_reset(task, index)`` after the common reset bookkeeping, before the
            first observation (e.g. to fill the task's episode rows); None: nothing.
        summary: one line for the docs.
        doc: the environment's Description and Starting State sections (markdown), put before
            the common sections (actions, observations, rewards, arguments).
        entry_point, vector_entry_point: Gymnasium entry points; by default the generic
            environments with ``task=name`` (which pickle and vectorise like the built-ins).
    """

    name: str
    env_id: str
    config: type
    potential: Any
    judge: Any
    params: Layout | None = None
    param_values: Callable[[Any], Any] | None = None
    episode: Layout | None = None
    info: Layout | None = None
    rewards: tuple[tuple[str, Any], ...] = ()
    start_length: Callable[[Any, float], float] = lambda config, full_length: full_length
    default_episode_s: float = 20_000.0
    initial_helium_min: float = 0.5
    goal: Callable[[Any, int, int, float], tuple[float, bool]] | None = None
    goal_follows_drift: bool = True
    on_reset: Callable[[Any, Any], None] | None = None
    summary: str = ""
    doc: str = ""
    entry_point: str | None = None
    vector_entry_point: str | None = None
    _kernels: list = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"TaskSpec.name must be an identifier, got {self.name!r}")
        if not isinstance(self.env_id, str) or "-v" not in self.env_id:
            raise ValueError(
                f"TaskSpec.env_id must be a Gymnasium id 'namespace/Name-vN', got {self.env_id!r}"
            )
        for attr in ("potential", "judge"):
            if not hasattr(getattr(self, attr), "py_func"):
                raise TypeError(f"TaskSpec.{attr} must be a numba-compiled function (njit)")
        from tether_gym.tasks import kernel as _kernel

        for attr, common in (
            ("params", _kernel.PARAMS),
            ("episode", _kernel.EPISODE),
            ("info", _kernel.INFO),
        ):
            block = getattr(self, attr)
            if block is None:
                object.__setattr__(self, attr, common.after(f"{self.name} {attr}", "X_"))
            elif not isinstance(block, Layout) or block.start != common.end:
                raise ValueError(
                    f"TaskSpec.{attr} must be a Layout that starts after the common one "
                    f"(_kernel.{attr.upper() if attr != 'params' else 'PARAMS'}.after(...))"
                )
        self._add_reward_columns()
        if self.params.size() and self.param_values is None:
            raise ValueError("TaskSpec.param_values is needed with task parameters")
        clash = set(self.info.names) & set(_kernel.INFO.names)
        if clash or any(c.reset for c in self.info.fields):
            raise ValueError(
                f"TaskSpec.info: step-only columns with names of their own, got {sorted(clash)}"
            )

    def _add_reward_columns(self) -> None:
        """Check ``rewards`` and give each term its info column, ``reward_<name>``."""
        if not isinstance(self.rewards, tuple):
            raise TypeError("TaskSpec.rewards must be a tuple of (name, compiled term) pairs")
        names = []
        for pair in self.rewards:
            if not (isinstance(pair, tuple) and len(pair) == 2):
                raise TypeError(f"TaskSpec.rewards: expected (name, term) pairs, got {pair!r}")
            name, term = pair
            if not isinstance(name, str) or not name.isidentifier():
                raise ValueError(
                    f"TaskSpec.rewards: a term's name must be an identifier, got {name!r}"
                )
            if not hasattr(term, "py_func"):
                raise TypeError(f"TaskSpec.rewards: term {name!r} must be compiled (njit)")
            names.append(f"reward_{name}")
        if not names:
            return
        columns = tuple(col(n, "", f"the task's reward term {n[7:]!r}") for n in names)
        info = Layout(
            self.info.title, self.info.prefix, self.info.fields + columns, self.info.start
        )
        object.__setattr__(self, "info", info)  # Layout refuses a name given twice

    @property
    def kernels(self):
        """The task's compiled step (built on first use; see ``_kernel.make_kernels``)."""
        if not self._kernels:
            from tether_gym.tasks import kernel as _kernel

            rewards = tuple((self.info.index(f"reward_{n}"), term) for n, term in self.rewards)
            self._kernels.append(_kernel.make_kernels(self.potential, self.judge, rewards))
        return self._kernels[0]


# name -> (env id, module, entry point, vector entry point): the built-in tasks, registered
# when their module is imported. A new built-in task: one line here and its module.
_BUILTIN = {
    "deploy": (
        "tether_gym/Deploy-v2",
        "tether_gym.tasks.deploy",
        "tether_gym.envs:DeployEnv",
        "tether_gym.envs:DeployVectorEnv",
    ),
    "retrieve": (
        "tether_gym/Retrieve-v2",
        "tether_gym.tasks.retrieve",
        "tether_gym.envs:RetrieveEnv",
        "tether_gym.envs:RetrieveVectorEnv",
    ),
    "station": ("tether_gym/Station-v2", "tether_gym.tasks.station", None, None),
    "mission": ("tether_gym/Mission-v2", "tether_gym.tasks.mission", None, None),
}

_SPECS: dict[str, TaskSpec] = {}


def _gym_register(name: str, env_id: str, entry: str | None, vector_entry: str | None) -> None:
    from gymnasium.envs.registration import register, registry

    if env_id in registry:
        return
    kwargs = {} if entry else {"task": name}
    register(
        id=env_id,
        entry_point=entry or GENERIC_ENTRY_POINT,
        vector_entry_point=vector_entry or GENERIC_VECTOR_ENTRY_POINT,
        kwargs=kwargs,
    )


def register_builtin_envs() -> None:
    """Register the built-in tasks' Gymnasium ids (``import tether_gym`` does)."""
    for name, (env_id, _module, entry, vector_entry) in _BUILTIN.items():
        _gym_register(name, env_id, entry, vector_entry)


def register_task(spec: TaskSpec, *, replace: bool = False) -> TaskSpec:
    """Make a task known (and its Gymnasium id registered); returns ``spec``.

    Raises ValueError for a name or id already taken by another task (``replace=True``
    replaces a task of the same name and id, e.g. reloading the module that defines it).
    """
    if not isinstance(spec, TaskSpec):
        raise TypeError(f"register_task takes a TaskSpec, got {spec!r}")
    old = _SPECS.get(spec.name)
    builtin = _BUILTIN.get(spec.name)
    if builtin is not None and spec.env_id != builtin[0]:
        raise ValueError(f"task name {spec.name!r} is a built-in task's ({builtin[0]})")
    if old is not None and not replace and old is not spec:
        raise ValueError(f"a task named {spec.name!r} is registered already ({old.env_id})")
    for other in _SPECS.values():
        if other.env_id == spec.env_id and other.name != spec.name:
            raise ValueError(f"env id {spec.env_id!r} is task {other.name!r}'s")
    if old is not None and old.env_id != spec.env_id:
        raise ValueError(f"task {spec.name!r} is registered as {old.env_id}")
    _SPECS[spec.name] = spec
    if builtin is None:
        _gym_register(spec.name, spec.env_id, spec.entry_point, spec.vector_entry_point)
    return spec


def task_names() -> tuple[str, ...]:
    """The names of the known tasks: the built-in ones, then those registered since."""
    return tuple(_BUILTIN) + tuple(n for n in _SPECS if n not in _BUILTIN)


def env_ids() -> tuple[str, ...]:
    """The Gymnasium ids of the known tasks, in :func:`task_names` order."""
    return tuple(_BUILTIN[n][0] if n in _BUILTIN else _SPECS[n].env_id for n in task_names())


def get_task(name: str) -> TaskSpec:
    """The :class:`TaskSpec` of a task name (or its Gymnasium id); ValueError naming the
    known tasks for another, TypeError for a non-str."""
    if not isinstance(name, str):
        raise TypeError(f"task must be one of {task_names()} (a str), got {name!r}")
    if name not in _SPECS and name not in _BUILTIN:
        for n, env_id in zip(task_names(), env_ids(), strict=True):
            if name in (env_id, env_id.split("/")[-1]):
                name = n
                break
    if name not in _SPECS and name in _BUILTIN:
        importlib.import_module(_BUILTIN[name][1])  # registers it
    if name not in _SPECS:
        raise ValueError(f"task must be one of {task_names()}, got {name!r}")
    return _SPECS[name]
