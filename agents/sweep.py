"""Training and evaluation grids on Ray: Tune trials train, Ray tasks evaluate.

A grid is algorithm x training seed x learning rate x task; every trial trains a stable-baselines3
agent on the batched simulator (``tether_gym.envs.make_sb3_vec_env``) in chunks, reporting and
checkpointing after each chunk (so a failed trial is retried from its last checkpoint, up to
``max_failures`` times, and an interrupted sweep resumes with ``resume=True``). When the trials
are done, each trained model is evaluated at every wind percentile (and site) as one Ray task,
and everything is gathered into ``results.json``, ``results.csv`` and ``results.png``.

Ctrl-C stops Tune, which keeps every trial's last checkpoint and returns; a trial that has not
reached its ``timesteps`` is then unfinished, and ``run`` raises :class:`SweepInterrupted`
without evaluating anything or writing any results (no table is ever made of half-trained
models); ``resume=True`` continues the unfinished trials. Ctrl-C during the evaluation raises it
too, and a resume evaluates again.

It runs on an embedded local Ray by default, or on an existing cluster with ``address``
(``ray start --head`` on one machine, ``ray start --address HEAD:6379`` on the others, then
``--address auto`` on the head). A ``host:port`` (or ``ray://host:port``) address is probed
first and refused with a ``ConnectionError`` naming it when nothing answers within
``ADDRESS_TIMEOUT_S`` (``ray.init`` itself would retry forever). Ray is not a dependency of the
package: install ``ray[tune]`` (``pip install -e ".[sweep]"``) in its own environment (its
RLlib extra pins Gymnasium 1.2.2; tether_gym works under it).
"""

from __future__ import annotations

import csv
import importlib.util
import json
import logging
import os
import signal
import socket
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ALGOS = ("ppo", "sac")
TASKS = ("deploy", "retrieve")
# How long a cluster address is retried (a head that is starting) before it is refused.
ADDRESS_TIMEOUT_S = 10.0
INSTALL_HINT = 'pip install -e ".[sweep]"'


class RayNotInstalledError(ModuleNotFoundError):
    """Ray Tune (the ``sweep`` extra) is missing: the message says how to install it."""


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was stopped (Ctrl-C) before its results were complete; nothing was written.

    A ``KeyboardInterrupt``, so that code which does not know it still stops as on Ctrl-C.

    Attributes:
        unfinished: trials that had not reached their timesteps (0 when the evaluation was
            interrupted: every trial had finished training).
        total: trials in the grid.
        evaluating: the interruption came during the evaluation of the trained models.
    """

    def __init__(self, unfinished: int, total: int, evaluating: bool = False) -> None:
        self.unfinished, self.total, self.evaluating = unfinished, total, evaluating
        if evaluating:
            msg = f"interrupted while evaluating ({total} trials trained)"
        else:
            msg = f"interrupted with {unfinished} of {total} trials unfinished"
        super().__init__(f"{msg}; no results written (resume=True continues)")


@dataclass(frozen=True)
class SweepConfig:
    """A grid and how to run it (SI units where there are any).

    Attributes:
        algos: stable-baselines3 algorithms ("ppo", "sac").
        seeds: training seeds.
        learning_rates: learning rates to try.
        tasks: "deploy" and/or "retrieve".
        percentiles: Summer I wind percentiles of the evaluation.
        sites: named wind sites of the evaluation (``WindProfile`` names), besides Summer I.
        timesteps: training steps per trial.
        chunk: steps between reports and checkpoints.
        num_envs: environments per trial (one batched simulator).
        eval_episodes: evaluation episodes per (model, percentile).
        env_options: options for every environment (e.g. a short ``max_episode_s``).
        out: where results and Tune's trial directories go.
        address: a Ray cluster's address (None: an embedded local Ray).
        num_cpus: CPUs of the embedded Ray (None: all).
        max_failures: retries of a failed trial (from its last checkpoint).
        resume: continue the sweep stored under ``out`` (finished trials are kept).
        fail_once_dir: tests only: every trial fails once after its first checkpoint, leaving a
            marker file here.
    """

    algos: tuple[str, ...] = ("ppo",)
    seeds: tuple[int, ...] = (0, 1, 2)
    learning_rates: tuple[float, ...] = (3e-4,)
    tasks: tuple[str, ...] = ("deploy",)
    percentiles: tuple[float, ...] = (75.0, 90.0, 95.0)
    sites: tuple[str, ...] = ()
    timesteps: int = 20_000
    chunk: int = 4_096
    num_envs: int = 8
    eval_episodes: int = 4
    env_options: dict[str, Any] = field(default_factory=dict)
    out: str = "runs/sweep"
    address: str | None = None
    num_cpus: int | None = None
    max_failures: int = 2
    resume: bool = False
    fail_once_dir: str | None = None

    def __post_init__(self) -> None:
        for a in self.algos:
            if a not in ALGOS:
                raise ValueError(f"algos must be among {ALGOS}, got {a!r}")
        for t in self.tasks:
            if t not in TASKS:
                raise ValueError(f"tasks must be among {TASKS}, got {t!r}")
        for p in self.percentiles:
            if not 50.0 <= p <= 99.0:
                raise ValueError(f"percentiles must be in [50, 99], got {p}")
        if not (self.timesteps >= 1 and self.chunk >= 1 and self.num_envs >= 1):
            raise ValueError("timesteps, chunk and num_envs must be >= 1")
        if self.eval_episodes < 1 or self.max_failures < 0:
            raise ValueError("eval_episodes must be >= 1 and max_failures >= 0")
        if not (self.seeds and self.learning_rates and self.algos and self.tasks):
            raise ValueError("the grid needs at least one algo, seed, learning rate and task")


def _model(algo: str, venv, seed: int, learning_rate: float):
    from stable_baselines3 import PPO, SAC

    if algo == "ppo":
        return PPO(
            "MlpPolicy",
            venv,
            seed=seed,
            learning_rate=learning_rate,
            n_steps=max(16, 256 // venv.num_envs),
            batch_size=64,
            device="cpu",
            verbose=0,
        )
    return SAC(
        "MlpPolicy",
        venv,
        seed=seed,
        learning_rate=learning_rate,
        learning_starts=100,
        device="cpu",
        verbose=0,
    )


def train_trial(config: dict[str, Any]) -> None:
    """Tune's trainable: train in chunks, report and checkpoint after each."""
    import torch
    from ray import tune
    from stable_baselines3 import PPO, SAC

    from agents.evaluation import train_env_seed
    from tether_gym.envs import make_sb3_vec_env

    torch.set_num_threads(1)
    venv = make_sb3_vec_env(config["task"], config["num_envs"], **config["env_options"])
    venv.seed(train_env_seed(config["seed"]))  # in the protocol's train split
    start, restored = 0, 0
    ckpt = tune.get_checkpoint()
    if ckpt is not None:
        with ckpt.as_directory() as d:
            cls = PPO if config["algo"] == "ppo" else SAC
            model = cls.load(os.path.join(d, "model.zip"), env=venv, device="cpu")
            with open(os.path.join(d, "progress.json"), encoding="utf-8") as fh:
                start = restored = int(json.load(fh)["timesteps"])
    else:
        model = _model(config["algo"], venv, config["seed"], config["learning_rate"])
    done = start
    while done < config["timesteps"]:
        n = min(config["chunk"], config["timesteps"] - done)
        model.learn(n, reset_num_timesteps=False)
        done += n
        with tempfile.TemporaryDirectory() as d:
            model.save(os.path.join(d, "model.zip"))
            with open(os.path.join(d, "progress.json"), "w", encoding="utf-8") as fh:
                json.dump({"timesteps": done}, fh)
            metrics = {"timesteps": done, "restored_from": restored}
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(d))
        marker_dir = config.get("fail_once_dir")
        if marker_dir and done < config["timesteps"]:
            marker = Path(marker_dir) / f"{config['algo']}-{config['task']}-{config['seed']}"
            if not marker.exists():
                marker.touch()
                raise RuntimeError(f"injected failure after {done} steps (tests)")


def evaluate_model(
    model_zip: str,
    algo: str,
    task: str,
    wind: dict[str, Any],
    episodes: int,
    env_options: dict[str, Any],
) -> dict[str, float]:
    """Mean return, success and break rates of a trained model in one wind (a Ray task)."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import PPO, SAC

    import tether_gym  # noqa: F401
    from agents.evaluation import validation_seeds

    cls = PPO if algo == "ppo" else SAC
    model = cls.load(model_zip, device="cpu")
    from agents.base import ENV_IDS

    env = gym.make(ENV_IDS[task], **env_options, **wind)
    returns, success, broken = [], 0, 0
    # A sweep selects hyperparameters: it reads the protocol's validation seeds, never test ones.
    for ep_seed in validation_seeds(episodes):
        obs, _ = env.reset(seed=ep_seed)
        total, info = 0.0, {}
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(action)
            total += float(r)
            if term or trunc:
                break
        returns.append(total)
        success += bool(info.get("is_success", False))
        broken += bool(info.get("broken", False))
    env.close()
    return {
        "return_mean": float(np.mean(returns)),
        "success_rate": success / episodes,
        "break_rate": broken / episodes,
        "episodes": episodes,
    }


def _import_ray() -> tuple[Any, Any]:
    """``ray`` and ``ray.tune``, or :class:`RayNotInstalledError` naming the extra (Ray is not a
    dependency of the package)."""
    try:
        import ray
        from ray import tune
    except ModuleNotFoundError as exc:
        raise _not_installed(exc.name) from exc
    return ray, tune


def _require_ray() -> None:
    """Raise :class:`RayNotInstalledError` at once, before anything slow, when there is no Ray
    to import (it is only located, not imported)."""
    try:
        found = importlib.util.find_spec("ray") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise _not_installed("ray")


def _not_installed(name: str | None) -> RayNotInstalledError:
    """The error for a missing module of Ray Tune, with the command that installs it."""
    return RayNotInstalledError(
        f"the sweep needs Ray Tune (no module named {name!r}): {INSTALL_HINT}", name=name
    )


def _host_port(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of ``host:port``, ``[v6]:port`` or ``ray://host:port``; None for
    anything else (``auto``, ``local``, a port-less ``ray://host``), which is left to Ray."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def probe_address(
    address: str, timeout_s: float = ADDRESS_TIMEOUT_S, target: str | None = None
) -> None:
    """Raise ``ConnectionError`` naming ``address`` unless a TCP connection to it (or to
    ``target``, the ``host:port`` it resolves to) opens within ``timeout_s``, retried every half
    second; an address that is not ``host:port`` is not probed.

    ``ray.init`` retries an address with nothing behind it forever and silently; this bounds it.
    """
    hp = _host_port(target or address)
    if hp is None:
        return
    deadline = time.monotonic() + timeout_s
    while True:
        remaining = deadline - time.monotonic()
        try:
            with socket.create_connection(hp, timeout=max(0.1, min(2.0, remaining))):
                return
        except OSError as exc:
            error = exc
        if time.monotonic() + 0.5 >= deadline:
            break
        time.sleep(0.5)
    where = address if target is None else f"{address} ({target})"
    raise ConnectionError(
        f"no Ray cluster answers at {where} (tried for {timeout_s:g} s: {error}); start one "
        "with `ray start --head`, or leave the address out for a local Ray"
    )


def _connect(ray: Any, cfg: SweepConfig) -> None:
    """Start the embedded Ray, or join ``cfg.address`` (``auto`` is first resolved as Ray would
    and probed; ``run`` probes a ``host:port`` one before importing Ray)."""
    if ray.is_initialized():
        return
    if not cfg.address:
        ray.init(
            num_cpus=cfg.num_cpus,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,  # not "Started a local Ray instance" and the like
        )
        return
    if cfg.address == "auto":  # the address Ray would pick (RAY_ADDRESS, the last `ray start`)
        try:
            from ray._private.services import canonicalize_bootstrap_address
        except ImportError:  # a private helper: without it Ray is left to find the cluster
            canonicalize_bootstrap_address = None
        if canonicalize_bootstrap_address is not None:
            try:
                target = canonicalize_bootstrap_address("auto")
            except ConnectionError as exc:
                raise ConnectionError(f"address 'auto': {exc}") from exc
            probe_address(cfg.address, target=target)
    ray.init(address=cfg.address, log_to_driver=False, logging_level=logging.WARNING)


def _say(message: str) -> None:
    """One line of the sweep's progress, on stdout at once."""
    print(f"sweep: {message}", flush=True)


def _trial_label(config: dict[str, Any]) -> str:
    return f"{config['algo']} {config['task']} seed {config['seed']} lr {config['learning_rate']:g}"


def _progress_callback(tune: Any) -> Any:
    """A Tune callback that reports each trial in one line a step (started, every report's
    steps of its total, retried, done, failed) in place of Tune's own tables, which redraw
    every trial's configuration and status every few seconds."""

    class Progress(tune.Callback):
        def __init__(self) -> None:
            self._number: dict[str, int] = {}

        def _name(self, trials: list[Any], trial: Any) -> str:
            if trial.trial_id not in self._number:
                self._number[trial.trial_id] = len(self._number) + 1
            return (
                f"trial {self._number[trial.trial_id]}/{len(trials)} ({_trial_label(trial.config)})"
            )

        def on_trial_start(self, iteration, trials, trial, **info) -> None:
            _say(f"{self._name(trials, trial)} started")

        def on_trial_result(self, iteration, trials, trial, result, **info) -> None:
            done, total = result.get("timesteps", 0), trial.config["timesteps"]
            _say(
                f"{self._name(trials, trial)}: {done:,}/{total:,} steps "
                f"({result.get('time_total_s', 0.0):.0f} s)"
            )

        def on_trial_recover(self, iteration, trials, trial, **info) -> None:
            _say(f"{self._name(trials, trial)} failed; retried from its last checkpoint")

        def on_trial_complete(self, iteration, trials, trial, **info) -> None:
            _say(f"{self._name(trials, trial)} done")

        def on_trial_error(self, iteration, trials, trial, **info) -> None:
            _say(f"{self._name(trials, trial)} failed for good (its error is in results.json)")

    return Progress()


# Tune's output settings while the sweep's trials run (a user's own setting is kept): the
# classic reporter, which verbose=0 silences (the new one prints a configuration box and a
# TensorBoard hint whatever the verbosity), and no warning that checkpoints come often (they
# come every chunk by design; a report is only a few KB).
_QUIET_TUNE = {
    "RAY_AIR_NEW_OUTPUT": "0",
    "TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S": "0",
}


@contextmanager
def _quiet_tune() -> Iterator[None]:
    """Tune's progress tables and notices off for the block (see ``_QUIET_TUNE``); the
    progress callback's lines say what happens."""
    added = [k for k in _QUIET_TUNE if k not in os.environ]
    os.environ.update({k: _QUIET_TUNE[k] for k in added})
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


@contextmanager
def _keep_sigint() -> Iterator[None]:
    """Put back the SIGINT handler after the block: ``tuner.fit()`` installs its own and leaves
    it in place, so a Ctrl-C in the evaluation after it would be logged and ignored."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def unfinished_trials(results: list[Any]) -> list[Any]:
    """The Tune results that neither reached their configured timesteps nor failed: the trials
    that an interruption stopped (or that never started)."""
    return [
        r
        for r in results
        if r.error is None and (r.metrics or {}).get("timesteps", 0) < r.config["timesteps"]
    ]


def run(cfg: SweepConfig) -> list[dict[str, Any]]:
    """Run the sweep (or resume it) and write results.json / results.csv / results.png under
    ``cfg.out``; returns the result rows (one per trial and evaluation wind).

    Raises :class:`SweepInterrupted` (writing nothing) when Ctrl-C stopped the training or the
    evaluation, ``ConnectionError`` when ``cfg.address`` does not answer and
    :class:`RayNotInstalledError` without Ray Tune.
    """
    _require_ray()
    if cfg.address:
        probe_address(cfg.address)  # a host:port one; at once, as importing Ray takes seconds
    ray, tune = _import_ray()
    trials = len(cfg.algos) * len(cfg.seeds) * len(cfg.learning_rates) * len(cfg.tasks)
    where = f"the Ray cluster at {cfg.address}" if cfg.address else "an embedded Ray"
    _say(f"{trials} trials of {cfg.timesteps:,} steps on {where} (starting it takes seconds)")
    _connect(ray, cfg)
    out = Path(cfg.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    space = {
        "algo": tune.grid_search(list(cfg.algos)),
        "seed": tune.grid_search(list(cfg.seeds)),
        "learning_rate": tune.grid_search(list(cfg.learning_rates)),
        "task": tune.grid_search(list(cfg.tasks)),
        "timesteps": cfg.timesteps,
        "chunk": cfg.chunk,
        "num_envs": cfg.num_envs,
        "env_options": dict(cfg.env_options),
        "fail_once_dir": cfg.fail_once_dir,
    }
    trainable = tune.with_resources(train_trial, {"cpu": 1})
    path = out / "tune"
    if cfg.resume and tune.Tuner.can_restore(str(path)):
        tuner = tune.Tuner.restore(str(path), trainable, resume_errored=True)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=space,
            tune_config=tune.TuneConfig(metric="timesteps", mode="max"),
            run_config=tune.RunConfig(
                name="tune",
                storage_path=str(out),
                failure_config=tune.FailureConfig(max_failures=cfg.max_failures),
                checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
                verbose=0,  # the progress callback's lines instead of Tune's tables
                callbacks=[_progress_callback(tune)],
            ),
        )
    with _keep_sigint(), _quiet_tune():
        results = list(tuner.fit())
    unfinished = unfinished_trials(results)
    if unfinished:
        raise SweepInterrupted(len(unfinished), len(results))
    try:
        rows = _evaluate(ray, results, cfg, out)
        errors = [str(r.error) for r in results if r.error is not None]
        _write(out, {"config": asdict(cfg), "rows": rows, "failed_trials": errors})
    except KeyboardInterrupt:
        raise SweepInterrupted(0, len(results), evaluating=True) from None
    return rows


def _evaluate(ray: Any, results: list[Any], cfg: SweepConfig, out: Path) -> list[dict[str, Any]]:
    """Keep each trained model under ``out/models`` and evaluate it in every wind (Ray tasks);
    one row per (trial, wind)."""
    winds = [{"wind_percentile": p} for p in cfg.percentiles]
    winds += [{"wind_profile": s} for s in cfg.sites]
    remote_eval = ray.remote(num_cpus=1)(evaluate_model)
    pending = []
    for result in results:
        if result.error is not None or result.checkpoint is None:
            continue
        c = result.config
        with result.checkpoint.as_directory() as d:
            name = f"{c['algo']}-{c['task']}-seed{c['seed']}-lr{c['learning_rate']:g}"
            keep = out / "models" / name
            keep.mkdir(parents=True, exist_ok=True)
            (keep / "model.zip").write_bytes(Path(d, "model.zip").read_bytes())
        for wind in winds:
            ref = remote_eval.remote(
                str(keep / "model.zip"),
                c["algo"],
                c["task"],
                wind,
                cfg.eval_episodes,
                dict(cfg.env_options),
            )
            pending.append((result, wind, ref))
    if pending:
        _say(f"evaluating {len(pending)} (model, wind) pairs of {cfg.eval_episodes} episodes")
    waiting = [ref for _r, _w, ref in pending]
    for done in range(1, len(pending) + 1):
        _ready, waiting = ray.wait(waiting, num_returns=1)
        _say(f"evaluated {done}/{len(pending)}")
    rows = []
    for result, wind, ref in pending:
        c = result.config
        metrics = ray.get(ref)
        rows.append(
            {
                "algo": c["algo"],
                "task": c["task"],
                "seed": c["seed"],
                "learning_rate": c["learning_rate"],
                "wind": wind.get("wind_profile", f"summer_i p{wind.get('wind_percentile')}"),
                "timesteps": result.metrics.get("timesteps"),
                "restored_from": result.metrics.get("restored_from"),
                **metrics,
            }
        )
    return rows


def _write(out: Path, doc: dict[str, Any]) -> None:
    """results.csv and results.png, then results.json, each written whole (a temporary file
    renamed): an interruption never leaves a truncated one, nor a results.json without them."""
    rows = doc["rows"]
    if rows:
        tmp = out / "results.csv.part"
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, out / "results.csv")
        _plot(rows, out / "results.png.part")
        os.replace(out / "results.png.part", out / "results.png")
    tmp = out / "results.json.part"
    tmp.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    os.replace(tmp, out / "results.json")


def _plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Mean return per evaluation wind, one line per (algo, task, learning rate), seeds as
    points around their mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4))
    winds = sorted({r["wind"] for r in rows})
    for key in sorted({(r["algo"], r["task"], r["learning_rate"]) for r in rows}):
        means = []
        for i, wind in enumerate(winds):
            vals = [
                r["return_mean"]
                for r in rows
                if (r["algo"], r["task"], r["learning_rate"]) == key and r["wind"] == wind
            ]
            ax.scatter([i] * len(vals), vals, s=10, alpha=0.5)
            means.append(np.mean(vals) if vals else np.nan)
        ax.plot(range(len(winds)), means, marker="o", label=f"{key[0]} {key[1]} lr {key[2]:g}")
    ax.set_xticks(range(len(winds)), winds, rotation=20)
    ax.set_ylabel("mean return")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
