"""Agent specs to table entries: rule-based agents, shipped policies, policy folders, training
runs given by glob or ``NAME=PATTERN[,...]`` (several runs of one agent as one entry)."""

from __future__ import annotations

import glob
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.base import check_task
from agents.policy import policy_files, policy_path, shipped_policies
from agents.registry import (
    PLANNERS,
    is_controller,
    unknown_agent,
)

GLOB_CHARS = frozenset("*?[")


@dataclass(frozen=True)
class AgentEntry:
    """One row group of the tables: a rule-based agent, or a learned agent's training runs.

    Attributes:
        name: the entry's name in the tables.
        specs: what :func:`agents.registry.make_agent` builds, one per run.
        labels: each run's label (``"seed 3"``; the spec where seeds repeat; ``""`` alone).
        train_seeds: each run's training seed (None for rule-based agents).
        task: the task the policies were trained for (None: a rule-based agent, any task).
    """

    name: str
    specs: tuple[str, ...]
    labels: tuple[str, ...]
    train_seeds: tuple[int | None, ...]
    task: str | None

    @property
    def n_runs(self) -> int:
        return len(self.specs)


@dataclass(frozen=True)
class _Policy:
    spec: str
    name: str
    task: str
    seed: int | None
    kind: str


def _policy_info(spec: str) -> _Policy:
    files = policy_files(policy_path(spec))
    if files.agent_json is None:
        raise FileNotFoundError(f"{spec}: no agent.json beside {files.model} or above it")
    meta = json.loads(files.agent_json.read_text())
    name = meta.get("name", files.model.parent.name)
    if files.kind == "checkpoint":
        name, kind = f"{name}@{files.steps}", f"checkpoint {files.steps}"
    elif files.kind == "best":
        name, kind = f"{name}@best", "best"
    else:
        kind = "final"
    seed = meta.get("seed")
    return _Policy(spec, name, meta["task"], None if seed is None else int(seed), kind)


def _unknown(spec: str, task: str) -> ValueError:
    return unknown_agent(spec, task)


def _expand(pattern: str) -> list[str]:
    """The files or folders a glob pattern matches (sorted), or the pattern if it has none."""
    if GLOB_CHARS & set(pattern):
        found = sorted(glob.glob(pattern))
        if not found:
            raise ValueError(f"agent pattern {pattern!r} matches no file or folder")
        return found
    return [pattern]


def _group(name: str, pols: list[_Policy]) -> AgentEntry:
    tasks = {p.task for p in pols}
    if len(tasks) > 1:
        raise ValueError(f"agent {name!r}: its runs were trained for different tasks {tasks}")
    seeds = [p.seed for p in pols]
    distinct = len(set(seeds)) == len(seeds) and None not in seeds
    labels = (
        tuple(f"seed {s}" for s in seeds)
        if len(pols) > 1 and distinct
        else tuple(p.spec for p in pols)
        if len(pols) > 1
        else ("",)
    )
    return AgentEntry(name, tuple(p.spec for p in pols), labels, tuple(seeds), tasks.pop())


def _policies(paths: list[str], spec: str) -> list[_Policy]:
    """The policies at ``paths`` (what ``spec`` names); a missing agent.json is a ValueError."""
    try:
        return [_policy_info(p) for p in paths]
    except FileNotFoundError as err:
        raise ValueError(f"agent {spec!r}: {err}") from err


def _is_rule_based(spec: str) -> bool:
    return is_controller(spec) or spec in PLANNERS


def _classify(spec: str, task: str) -> tuple[str, Any]:
    """What one spec stands for: ``("entry", AgentEntry)``; ``("loose", policy)`` for a policy
    folder given on its own (grouped later with others of its name and kind); or ``("skip",
    reason)`` for ``ppo``/``sac``/``tqc`` where no such policy ships for ``task``."""
    head, sep, tail = spec.partition("=")
    if sep and head and not Path(spec).exists() and "/" not in head:
        paths = [p for pat in tail.split(",") if pat for p in _expand(pat)]
        if not paths:
            raise ValueError(f"agent {spec!r}: no pattern after {head}=")
        return "entry", _group(head, _policies(paths, spec))
    if _is_rule_based(spec):
        return "entry", AgentEntry(spec, (spec,), ("",), (None,), None)
    if spec in ("ppo", "sac", "tqc"):
        key = f"{spec}-{task}"
        if key not in shipped_policies():
            return "skip", f"no shipped {key} policy"
        return "entry", _group(key, _policies([key], spec))
    if GLOB_CHARS & set(spec):
        pols = _policies(_expand(spec), spec)
        names = {p.name for p in pols}
        name = names.pop() if len(names) == 1 else spec
        return "entry", _group(name, pols)
    try:
        policy_path(spec)
    except FileNotFoundError:
        raise _unknown(spec, task) from None
    (pol,) = _policies([spec], spec)
    if spec in shipped_policies():
        return "entry", _group(pol.name, [pol])
    return "loose", pol


def _loose_entries(pols: list[_Policy]) -> list[AgentEntry]:
    """Policy folders given one by one that share a name and kind: one entry when their seeds
    differ, otherwise one entry each, named with its spec."""
    seeds = [p.seed for p in pols]
    if len(pols) > 1 and (None in seeds or len(set(seeds)) < len(seeds)):
        return [_group(f"{p.name} ({p.spec})", [p]) for p in pols]
    return [_group(pols[0].name, pols)]


def _distinct_names(entries: list[AgentEntry]) -> list[AgentEntry]:
    """The entries, renamed where names repeat: with their specs, then ``"name #2"``, ..."""
    names = [e.name for e in entries]
    seen: set[str] = set()
    out = []
    for e in entries:
        name = e.name
        if names.count(name) > 1 and e.specs != (name,):
            name = f"{name} ({','.join(e.specs)})"
        k = 2
        while name in seen:  # the same agent twice: "name #2"
            name, k = f"{e.name} #{k}", k + 1
        seen.add(name)
        out.append(
            e if name == e.name else AgentEntry(name, e.specs, e.labels, e.train_seeds, e.task)
        )
    return out


def resolve_agents(
    specs: Sequence[str], task: str
) -> tuple[list[AgentEntry], list[tuple[str, str]]]:
    """The agent entries of ``specs`` for ``task``, and ``(spec, reason)`` for those skipped
    (policies trained for another task; ``ppo``/``sac`` where no such policy ships).

    A spec is a rule-based agent's name (``constant-<rate>mps`` for any constant rate), a
    shipped policy's name (``ppo`` alone: ``ppo-<task>``),
    a policy folder, a training run's ``best/``, a checkpoint zip, a glob of policies (one entry)
    or ``NAME=PATTERN[,PATTERN...]`` (one entry named NAME). Policy folders given one by one
    whose agent.json share the name and kind (final, best, checkpoint) and differ in seed are
    one entry too. Raises ValueError for an unknown agent.
    """
    check_task(task)
    skipped: list[tuple[str, str]] = []
    loose: dict[str, list[_Policy]] = {}  # by name and kind: policy folders given one by one
    order: list[tuple[str, Any]] = []
    for spec in specs:
        spec = str(spec)
        kind, item = _classify(spec, task)
        if kind == "skip":
            skipped.append((spec, item))
        elif kind == "entry":
            order.append((kind, item))
        else:
            key = f"{item.name}\0{item.kind}"
            if key not in loose:
                loose[key] = []
                order.append(("loose", key))
            loose[key].append(item)
    entries: list[AgentEntry] = []
    for kind, item in order:
        entries.extend([item] if kind == "entry" else _loose_entries(loose[item]))
    kept = []
    for e in entries:
        if e.task is not None and e.task != task:
            skipped.append((e.name, f"trained for {e.task!r}, not {task!r}"))
        else:
            kept.append(e)
    return _distinct_names(kept), skipped
