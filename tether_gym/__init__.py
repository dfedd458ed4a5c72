"""tether_gym: a high-altitude tethered-balloon simulator and winch-control RL benchmark.

Importing the package registers the Gymnasium environments of the built-in tasks,
``tether_gym/Deploy-v2``, ``Retrieve-v2`` and ``Station-v2`` (the environment and task modules
themselves load only when one is made); :mod:`tether_gym.tasks` registers more
(``register_task``). The registration waits for Gymnasium: if it is not imported yet, it
happens as soon as it is, so ``import tether_gym.physics`` (the physics alone) never imports
Gymnasium.
"""

from __future__ import annotations

import importlib.abc
import sys

from tether_gym.tasks import env_ids as _env_ids
from tether_gym.tasks import register_builtin_envs as _register_builtin_envs

__version__ = "0.2.0"

ENV_IDS = _env_ids()
"""The built-in tasks' Gymnasium ids (``tether_gym.tasks.env_ids()``: registered ones too)."""


class _RegisterAfter(importlib.abc.Loader):
    """Gymnasium's own loader, then the built-in environments' registration."""

    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module) -> None:
        self.inner.exec_module(module)
        module.__loader__ = module.__spec__.loader = self.inner  # leave no trace behind
        _register_builtin_envs()


class _OnGymnasiumImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps the loader of ``gymnasium`` when it is first imported."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        for finder in sys.meta_path:  # as the import system would, without this finder
            find = getattr(finder, "find_spec", None)
            spec = find(name, path, target) if find is not None else None
            if spec is not None:
                if spec.loader is not None:
                    spec.loader = _RegisterAfter(spec.loader)
                return spec
        return None


if "gymnasium" in sys.modules:
    _register_builtin_envs()
elif not any(isinstance(f, _OnGymnasiumImport) for f in sys.meta_path):
    sys.meta_path.insert(0, _OnGymnasiumImport())


def make_vec(task: str, num_envs: int = 1, **options):
    """The native vector environment (a Gymnasium ``VectorEnv``) of ``num_envs`` systems of
    a task, by name (``tether_gym.tasks.task_names()``) or Gymnasium id: the same as
    ``gymnasium.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
    **options)``."""
    import gymnasium as gym

    from tether_gym.tasks import get_task

    spec = get_task(task)
    return gym.make_vec(spec.env_id, num_envs, vectorization_mode="vector_entry_point", **options)
