"""MODEL_CARD.md of a training run."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import yaml

from agents.evaluation import format_table


def write_model_card(path: Path, s: dict[str, Any]) -> None:
    """MODEL_CARD.md: algorithm, environment, timesteps, seed, wall time, evaluation, command."""
    lines = [
        f"# {s['name']}: {s['algo'].upper()} on {s['env_id']}",
        "",
        "| field | value |",
        "| --- | --- |",
        f"| algorithm | {'sb3-contrib' if s['algo'] == 'tqc' else 'stable-baselines3'} "
        f"{s['algo'].upper()} |",
        f"| environment | `{s['env_id']}` |",
        f"| training env_kwargs | `{json.dumps(s['env_kwargs'])}` |",
        f"| observations dropped | {', '.join(s['drop_observations']) or 'none'} |",
        f"| residual on | {_residual_text(s.get('residual_agent'))} |",
        f"| timesteps | {_steps_text(s)} |",
        f"| parallel envs | {s['n_envs']} |",
        f"| seed | {s['seed']} (environments seeded from {s.get('env_seed', s['seed']):,}, "
        "train split) |",
        f"| wall time | {_wall_text(s)} |",
    ]
    if s.get("resumed_from"):
        lines.append(f"| resumed from | `{s['resumed_from']}` |")
    if s.get("interrupted"):
        lines.append(
            f"| stopped early | interrupted at {s['timesteps']:,} of "
            f"{s.get('requested_timesteps', 0):,} steps; this is the model as it stood |"
        )
    lines += [
        "",
        "## Hyperparameters",
        "",
        "```yaml",
        yaml.safe_dump(_plain(s["hyperparams"]), sort_keys=True).rstrip(),
        "```",
    ]
    if s.get("last_eval"):
        e = s["last_eval"]
        v = s.get("validation_setup") or {}
        pcts = ", ".join(f"p{p:g}" for p in v.get("percentiles", []))
        seeds = v.get("seeds", [])
        where = (
            f"the validation split's seeds {seeds[0]:,}-{seeds[-1]:,} ({len(seeds)} per "
            f"percentile, at {pcts}; the same paired episodes every time)"
            if seeds
            else "fixed seeds"
        )
        lines += [
            "",
            "## Evaluation during training (checkpoint selection)",
            "",
            f"On {where}, with the training env_kwargs: mean return {e['mean_reward']:.1f} at "
            f"{e['timesteps']:,} steps (best {e['best_mean_reward']:.1f} at "
            f"{e['best_timesteps']:,}; that model is in `best/` of the training folder).",
        ]
    if s.get("card_eval"):
        doc = s["card_eval"]
        lines += [
            "",
            "## Evaluation",
            "",
            f"`agents.evaluation`, suite `{doc['suite']}` (seeds {doc['seeds']}), env_kwargs "
            f"`{json.dumps(doc['env_kwargs'])}`"
            + (" (the benchmark's conditions):" if s.get("card_benchmark", True) else ":"),
            "",
            format_table(doc),
        ]
    lines += ["", "## Command", "", "```", s.get("command") or "(called from Python)", "```", ""]
    path.write_text("\n".join(lines))


def _steps_text(s: dict[str, Any]) -> str:
    done, asked = s["timesteps"], s.get("requested_timesteps")
    if asked is None or asked == done or s.get("interrupted"):
        return f"{done:,}"
    return f"{done:,} (asked for {asked:,}; {s['algo'].upper()} trains whole rollouts)"


def _wall_text(s: dict[str, Any]) -> str:
    text = (
        f"{s['wall_s'] / 60:.1f} min ({s['learn_wall_s'] / 60:.1f} min learning) on one CPU thread"
    )
    segments = (s.get("training") or {}).get("segments", [])
    if len(segments) > 1:
        text += f", {len(segments)} segments together (resumed)"
    if not (s.get("training") or {}).get("complete", True):
        text += "; at least: the segments before the resume did not record their wall time"
    return text


def _residual_text(spec) -> str:
    if not spec:
        return "nothing (the policy's action is the action)"
    return f"`{spec['name']}` {json.dumps(spec['kwargs'])} (action = base + policy, clipped)"


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, float) and math.isinf(v):
        return str(v)
    return v
