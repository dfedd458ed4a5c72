"""The ``clients`` group: tether_gym driven by the RL libraries themselves.

Installed by ``pip install -e ".[clients]"`` and run by ``python -m pytest -m clients`` (the
default run leaves it out). A missing client is a failure here, not a skip, except RLlib, whose
extra pins an older Gymnasium and so lives in a virtual environment of its own.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# Short episodes (10 steps of 10 s from 5 km of cable) keep a client's loop cheap.
FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def _run_python(args: list[str], cwd: Path, timeout: float = 600.0) -> subprocess.CompletedProcess:
    """Run ``python ARGS`` as a client would (fresh interpreter, repository on the path)."""
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip
    if proc.returncode != 0:
        pytest.fail(
            f"python {' '.join(args)} exited {proc.returncode}\n--- stdout\n{proc.stdout[-4000:]}"
            f"\n--- stderr\n{proc.stderr[-6000:]}"
        )
    return proc


@pytest.fixture
def run_python():
    """``run_python(args, cwd, timeout=600)``: run ``python ARGS``, fail the test on an error."""
    return _run_python


@pytest.fixture
def root() -> Path:
    """The repository root."""
    return ROOT


@pytest.fixture
def fast() -> dict:
    """Environment options for 10-step episodes."""
    return dict(FAST)
