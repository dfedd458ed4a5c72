"""Playing a suite's episodes: one batched vector environment per agent and wind percentile, one
record per seed (the first episode of each sub-environment)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import tether_gym  # noqa: F401  (registers the environments)
from agents.base import ENV_IDS, Agent, check_task

OUTCOMES = ("success", "break", "ground", "diverged", "timeout")
"""An episode's outcome class (its record's ``outcome``): the task done; the cable broken; the
balloon out of lift (``info["ground_contact"]``: the balloon down at the winch's level, or a
slack cable); the integration failed; the time limit. (The cable lying on the ground at the
winch, ``info["cable_on_ground"]``, is a state with a cost, not an outcome.)"""

# Per-episode metrics (keys of each episode's record) and the aggregated ones of a table row.
EPISODE_KEYS = (
    "seed",
    "outcome",
    "success",
    "broken",
    "truncated",
    "return",
    "steps",
    "peak_tension_ratio",
    "peak_dynamic_pressure_pa",
    "time_to_goal_s",
    "max_downrange_km",
    "final_altitude_km",
    "final_cable_km",
    "helium_used_pct",
    "cost_steps",
    "station_time_s",
)
NUMERIC_KEYS = tuple(k for k in EPISODE_KEYS if k != "outcome")


def run_episodes(
    make_agent: Callable[[], Agent],
    task: str,
    percentile: float,
    seeds: Sequence[int],
    env_kwargs: dict[str, Any] | None = None,
    progress: Callable[[int, int, int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Play the first episode of ``len(seeds)`` sub-environments; one record per seed.

    ``make_agent()`` builds the agent; a ``stateless`` agent acts on the whole batch, otherwise
    every episode gets its own instance reset with the episode's seed. ``progress(step,
    max_steps, episodes_done, episodes)``, if given, is called after every step.
    """
    check_task(task)
    n = len(seeds)
    kwargs = dict(env_kwargs or {})
    kwargs["wind_percentile"] = float(percentile)
    env = gym.make_vec(ENV_IDS[task], num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    obs, info = env.reset(seed=list(seeds))
    first = make_agent()
    if first.stateless:
        first.reset(seed=None)
        agents = None
    else:
        agents = [first] + [make_agent() for _ in range(n - 1)]
        for a, s in zip(agents, seeds, strict=True):
            a.reset(seed=int(s))
    helium0 = np.asarray(info["helium_mass_kg"], dtype=float).copy()
    max_steps = int(getattr(env.unwrapped, "max_episode_steps", 0) or 0)
    done = np.zeros(n, dtype=bool)
    rec = {
        "return": np.zeros(n),
        "steps": np.zeros(n, dtype=int),
        "peak_tension_ratio": np.asarray(info["tension_ratio_max"], dtype=float).copy(),
        "peak_dynamic_pressure_pa": np.asarray(info["dynamic_pressure_pa"], dtype=float).copy(),
        "max_downrange_km": np.abs(np.asarray(info["downrange_m"], dtype=float)) / 1000.0,
        "cost_steps": np.zeros(n),
        "outcome": np.full(n, "timeout", dtype=object),
        "success": np.zeros(n, dtype=bool),
        "broken": np.zeros(n, dtype=bool),
        "truncated": np.zeros(n, dtype=bool),
        "time_to_goal_s": np.full(n, np.nan),
        "final_altitude_km": np.zeros(n),
        "final_cable_km": np.zeros(n),
        "helium_used_pct": np.zeros(n),
        "station_time_s": np.zeros(n),
    }
    while not done.all():
        if agents is None:
            actions = first.act_batch(obs)
        else:
            actions = np.stack([a.act(o) for a, o in zip(agents, obs, strict=True)])
        obs, reward, terminated, truncated, info = env.step(actions)
        live = ~done
        rec["return"][live] += reward[live]
        rec["steps"][live] += 1
        for key, src in (
            ("peak_tension_ratio", "tension_ratio_peak"),
            ("peak_dynamic_pressure_pa", "dynamic_pressure_pa"),
        ):
            rec[key][live] = np.maximum(rec[key][live], np.asarray(info[src])[live])
        drift = np.abs(np.asarray(info["downrange_m"])) / 1000.0
        rec["max_downrange_km"][live] = np.maximum(rec["max_downrange_km"][live], drift[live])
        rec["cost_steps"][live] += np.asarray(info["cost"])[live]
        ended = live & (terminated | truncated)
        if ended.any():
            succ = np.asarray(info["is_success"], dtype=bool)
            rec["success"][ended] = succ[ended]
            rec["broken"][ended] = np.asarray(info["broken"], dtype=bool)[ended]
            rec["truncated"][ended] = truncated[ended] & ~terminated[ended]
            for cls, flag in (
                ("success", succ),
                ("break", np.asarray(info["broken"], dtype=bool)),
                ("ground", np.asarray(info["ground_contact"], dtype=bool)),
                ("diverged", np.asarray(info["diverged"], dtype=bool)),
            ):
                rec["outcome"][ended & flag & terminated] = cls
            t = np.asarray(info["time_s"], dtype=float)
            rec["time_to_goal_s"][ended & succ] = t[ended & succ]
            rec["final_altitude_km"][ended] = np.asarray(info["altitude_m"])[ended] / 1000.0
            rec["final_cable_km"][ended] = np.asarray(info["cable_length_m"])[ended] / 1000.0
            rec["station_time_s"][ended] = np.asarray(info["station_time_s"])[ended]
            vented = np.asarray(info["helium_vented_kg"], dtype=float)
            rec["helium_used_pct"][ended] = 100.0 * vented[ended] / helium0[ended]
            done |= ended
        if progress is not None:
            progress(int(rec["steps"].max()), max_steps, int(done.sum()), n)
    env.close()
    out = []
    for i, s in enumerate(seeds):
        row: dict[str, Any] = {"seed": int(s)}
        for key in EPISODE_KEYS[1:]:
            v = rec[key][i]
            row[key] = v.item() if hasattr(v, "item") else v
        out.append(row)
    return out
