"""The Ray sweep on an embedded local Ray with two CPUs: a trial killed after its first
checkpoint is retried from it, and every trial's results are gathered; Ctrl-C during the
training or the evaluation writes no results and exits 130, and ``--resume`` finishes the
sweep; an address with no cluster behind it fails fast (needs ray[tune]; CI runs it in the
RLlib environment)."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.clients
ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "sweep.py"
# One PPO trial of 30 chunks of 64 steps (about half a second each on two cores): long enough
# to be interrupted after its first checkpoint, short enough to finish on --resume.
TINY = [
    "--seeds", "0", "--percentiles", "75", "--timesteps", "1920", "--chunk", "64",
    "--num-envs", "2", "--eval-episodes", "1", "--env-options", '{"max_episode_s": 200.0}',
    "--num-cpus", "2",
]  # fmt: skip


def _popen(args: list[str], log: Path) -> subprocess.Popen:
    """``python scripts/sweep.py ARGS`` in its own process group (as a terminal's job, which
    Ctrl-C signals as a whole), stdout and stderr into ``log``."""
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
    with open(log, "w", encoding="utf-8") as fh:
        return subprocess.Popen(
            [sys.executable, str(SCRIPT), *args],
            cwd=ROOT,
            env=env,
            stdout=fh,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )


def _reports(out: Path) -> int:
    """Reports that Tune has processed for the sweep's trials (lines of their result.json,
    written by the driver). Tune sends a trial on only after the checkpoint of its report is
    registered, so a second report means that the first checkpoint is in the sweep's state."""
    return sum(len(p.read_text().splitlines()) for p in out.glob("tune/*/result.json"))


def _wait(proc: subprocess.Popen, timeout: float, log: Path) -> int:
    """The exit status, or kill the process group and fail after ``timeout`` seconds."""
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        pytest.fail(f"still running after {timeout:.0f} s\n{log.read_text()[-4000:]}")


def test_tiny_sweep_retries_a_killed_trial_and_loses_nothing(tmp_path, monkeypatch, capsys):
    import agents.sweep as sweep
    from agents.sweep import SweepConfig, SweepInterrupted, run

    marks = tmp_path / "marks"
    marks.mkdir()
    cfg = SweepConfig(
        algos=("ppo",),
        seeds=(0, 1),
        tasks=("deploy",),
        percentiles=(75.0, 90.0),
        timesteps=128,
        chunk=64,
        num_envs=2,
        eval_episodes=1,
        env_options={"max_episode_s": 200.0},
        out=str(tmp_path / "sweep"),
        num_cpus=2,
        max_failures=1,
        fail_once_dir=str(marks),
    )
    evaluate = sweep._evaluate
    # Python's own Ctrl-C handler, whatever an earlier test's Ray left installed (on
    # 2026-12-22, after test_rllib, the handler in place ignored the signal: the evaluation ran
    # to its end and this test failed; run() puts back the handler it found).
    found = signal.signal(signal.SIGINT, signal.default_int_handler)

    def ctrl_c_then_evaluate(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C as the evaluation starts
        time.sleep(10.0)
        return evaluate(*args, **kwargs)

    try:
        # An interrupted evaluation writes nothing; resuming the trained sweep evaluates it.
        monkeypatch.setattr(sweep, "_evaluate", ctrl_c_then_evaluate)
        with pytest.raises(SweepInterrupted) as info:
            run(cfg)
        assert info.value.evaluating and info.value.total == 2
        assert not (tmp_path / "sweep" / "results.json").exists()
        monkeypatch.setattr(sweep, "_evaluate", evaluate)
        rows = run(dataclasses.replace(cfg, resume=True))
    finally:
        ray.shutdown()
        signal.signal(signal.SIGINT, found)
    # Both trials were killed once (after their first 64-step checkpoint) and finished.
    assert sorted(p.name for p in marks.iterdir()) == ["ppo-deploy-0", "ppo-deploy-1"]
    assert len(rows) == 2 * 2, rows
    assert all(r["timesteps"] == 128 for r in rows), rows
    assert all(r["restored_from"] == 64 for r in rows), rows  # resumed, not restarted
    doc = json.loads((tmp_path / "sweep" / "results.json").read_text())
    assert doc["failed_trials"] == [] and len(doc["rows"]) == 4
    with open(tmp_path / "sweep" / "results.csv", encoding="utf-8") as fh:
        assert len(list(csv.DictReader(fh))) == 4
    assert (tmp_path / "sweep" / "results.png").stat().st_size > 0
    winds = {r["wind"] for r in rows}
    assert winds == {"summer_i p75.0", "summer_i p90.0"}
    _check_quiet(capsys.readouterr().out, trials=2, evaluations=4, retried=True)


def _check_quiet(text: str, trials: int, evaluations: int, retried: bool = False) -> None:
    """The sweep's own progress lines, and none of Tune's tables and notices."""
    for noise in ("Trial status", "Configuration for experiment", "TensorBoard", "snapshotting"):
        assert noise not in text, f"{noise!r} printed:\n{text[-4000:]}"
    ours = [line for line in text.splitlines() if line.startswith("sweep: ")]
    assert f"sweep: {trials} trials of" in ours[0], ours
    for n in range(1, trials + 1):
        assert any(f"trial {n}/{trials} (" in x and x.endswith(" done") for x in ours), ours
    assert f"sweep: evaluated {evaluations}/{evaluations}" in ours, ours
    if retried:
        assert any("retried from its last checkpoint" in x for x in ours), ours


def test_ctrl_c_exits_130_writes_nothing_and_resume_finishes_the_sweep(tmp_path):
    out = tmp_path / "sweep"
    log = tmp_path / "sweep.log"
    proc = _popen([*TINY, "--out", str(out)], log)
    try:
        deadline = time.monotonic() + 300.0
        while _reports(out) < 2:  # the trial is training, its first checkpoint registered
            assert proc.poll() is None, f"exited {proc.returncode}\n{log.read_text()[-4000:]}"
            assert time.monotonic() < deadline, log.read_text()[-4000:]
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal signals the whole job
        rc = _wait(proc, 120.0, log)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = log.read_text()
    assert rc == 130, text[-4000:]
    assert "Traceback" not in text, text[-4000:]
    for name in ("results.json", "results.csv", "results.png", "models"):
        assert not (out / name).exists(), name  # nothing from a half-trained model
    ours = [line for line in text.splitlines() if line.startswith("sweep.py: ")]
    assert len(ours) == 1, text[-4000:]
    assert "1 of 1 trials unfinished" in ours[0] and "--resume" in ours[0], ours

    proc = _popen([*TINY, "--out", str(out), "--resume"], log)
    assert _wait(proc, 400.0, log) == 0, log.read_text()[-4000:]
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert len(rows) == 1 and rows[0]["timesteps"] == 1920, rows
    assert rows[0]["restored_from"] >= 64, rows  # continued from its checkpoint
    _check_quiet(log.read_text(), trials=1, evaluations=1)


def test_an_address_with_no_cluster_fails_within_30_s_naming_it(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{s.getsockname()[1]}"  # released: nothing listens there
    log = tmp_path / "sweep.log"
    t0 = time.monotonic()
    proc = _popen(["--seeds", "0", "--address", address, "--out", str(tmp_path / "s")], log)
    rc = _wait(proc, 90.0, log)
    elapsed = time.monotonic() - t0
    text = log.read_text()
    assert rc == 1, text[-4000:]
    assert elapsed < 30.0, elapsed
    assert "Traceback" not in text, text[-4000:]
    assert text.strip().splitlines() == [text.strip()] and address in text, text[-4000:]
