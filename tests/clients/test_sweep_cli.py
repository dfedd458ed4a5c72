"""scripts/sweep.py and agents.sweep without Ray (the default test group): the missing-Ray
message, the help texts, how an interruption or an unreachable cluster ends the command line,
the address probe and the detection of unfinished trials."""

from __future__ import annotations

import importlib.util
import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from agents.sweep import SweepInterrupted, _host_port, probe_address, unfinished_trials

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "sweep.py"

# Runs scripts/sweep.py as __main__ with every import of ray refused, as where it is not installed.
NO_RAY = """
import runpy, sys

class _NoRay:
    def find_spec(self, name, path=None, target=None):
        if name == "ray" or name.startswith("ray."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, _NoRay())
sys.argv = [sys.argv[1], *sys.argv[2:]]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def _script():
    """scripts/sweep.py as a module (it is not in a package)."""
    spec = importlib.util.spec_from_file_location("sweep_cli", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _free_port() -> int:
    """A local TCP port with nothing listening on it (just released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_without_ray_the_cli_says_in_one_line_which_extra_to_install(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    args = [str(SCRIPT), "--seeds", "0", "--out", str(tmp_path / "sweep")]
    proc = subprocess.run(
        [sys.executable, "-c", NO_RAY, *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert 'pip install -e ".[sweep]"' in lines[0] and "'ray'" in lines[0], lines


def test_every_option_has_a_help_text():
    parser = _script().build_parser()
    missing = [a.dest for a in parser._actions if not a.help]
    assert missing == []


@pytest.mark.parametrize(
    ("exc", "expected"),
    [
        (SweepInterrupted(1, 2), "with 1 of 2 trials unfinished"),
        (SweepInterrupted(0, 2, evaluating=True), "while evaluating (2 trials trained)"),
        (KeyboardInterrupt(), "interrupted"),
    ],
)
def test_an_interrupted_sweep_exits_130_with_one_line_naming_resume(
    monkeypatch, capsys, tmp_path, exc, expected
):
    module = _script()

    def interrupted(cfg):
        raise exc

    monkeypatch.setattr(module, "run", interrupted)
    assert module.main(["--seeds", "0", "--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and "--resume" in err[0], err
    assert "no results written" in err[0], err


def test_an_unreachable_cluster_exits_1_with_one_line(monkeypatch, capsys, tmp_path):
    module = _script()

    def unreachable(cfg):
        raise ConnectionError(f"no Ray cluster answers at {cfg.address}")

    monkeypatch.setattr(module, "run", unreachable)
    assert module.main(["--address", "10.9.9.9:6379", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["sweep.py: no Ray cluster answers at 10.9.9.9:6379"], err


def test_host_port_of_the_address_forms():
    assert _host_port("10.0.0.1:6379") == ("10.0.0.1", 6379)
    assert _host_port("ray://head:10001") == ("head", 10001)
    assert _host_port("[::1]:6379") == ("::1", 6379)
    assert _host_port("auto") is None and _host_port("local") is None
    assert _host_port("ray://head") is None and _host_port("head:port") is None


def test_the_probe_names_an_address_with_nothing_behind_it_within_its_timeout():
    address = f"127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    with pytest.raises(ConnectionError, match=address):
        probe_address(address, timeout_s=1.5)
    assert time.monotonic() - t0 < 5.0


def test_the_probe_passes_a_listening_address_and_leaves_auto_to_ray():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        probe_address(f"127.0.0.1:{s.getsockname()[1]}", timeout_s=2.0)
        probe_address(f"ray://127.0.0.1:{s.getsockname()[1]}", timeout_s=2.0)
    probe_address("auto", timeout_s=0.1)  # not a host:port: returns at once


def test_unfinished_trials_are_those_short_of_their_timesteps_and_not_failed():
    def result(timesteps, error=None):
        metrics = {} if timesteps is None else {"timesteps": timesteps}
        return SimpleNamespace(error=error, metrics=metrics, config={"timesteps": 128})

    done, short, never, failed = result(128), result(64), result(None), result(64, "boom")
    assert unfinished_trials([done, short, never, failed]) == [short, never]
    assert unfinished_trials([done, failed]) == []
