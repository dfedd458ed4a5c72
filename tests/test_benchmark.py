"""The benchmark's quick mode runs and reports every measure (no timing assertions)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

pytest.importorskip("scipy")

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "benchmark.py"


def test_benchmark_quick_reports_every_measure(tmp_path):
    spec = importlib.util.spec_from_file_location("benchmark", SCRIPT)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    keys = {row["key"] for row in res["table"]}
    assert keys == set(bench.TARGETS), keys
    for row in res["table"]:
        assert math.isfinite(row["measured"]) and row["measured"] > 0, row
    # Accuracy is physics, not speed: the default integration must match the DOP853 reference.
    assert res["reference_final_altitude_rel_err"] < 1e-3, res["reference"]
    assert res["reference_peak_tension_rel_err"] < 1e-3, res["reference"]
    assert res["reference_worst_sample_rel_err"] < 1e-2, res["reference"]


def test_every_in_process_timer_reads_the_selectable_clock():
    """--cpu-time works by swapping the one clock every in-process measure reads."""
    import time

    spec = importlib.util.spec_from_file_location("benchmark_clock", SCRIPT)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench._CLOCK[0] is time.perf_counter  # wall time by default
    ticks = iter(range(1000))
    bench._CLOCK[0] = lambda: float(next(ticks))  # a fake clock: one tick per reading
    assert bench._now() == 0.0 and bench._now() == 1.0
    source = SCRIPT.read_text()
    in_process = source.split("def _import_time")[0] + source.split("def _render_frame_ms")[1]
    assert "perf_counter()" not in in_process.replace("[time.perf_counter]", "")


def test_n_links_reaches_every_environment_row_and_is_checked(tmp_path, monkeypatch, capsys):
    """--n-links N: every tether_gym environment the throughput rows make gets n_links=N."""
    import gymnasium as gym

    spec = importlib.util.spec_from_file_location("benchmark_links", SCRIPT)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    with pytest.raises(SystemExit):
        bench.main(["--quick", "--n-links", "0"])
    assert "--n-links must be in [1, 20], got 0" in capsys.readouterr().err
    seen = []
    make, make_vec = gym.make, gym.make_vec

    def spy(real):
        def call(env_id, *args, **kwargs):
            if str(env_id).startswith("tether_gym"):
                seen.append(kwargs.get("n_links"))
            return real(env_id, *args, **kwargs)

        return call

    monkeypatch.setattr(gym, "make", spy(make))
    monkeypatch.setattr(gym, "make_vec", spy(make_vec))
    monkeypatch.setattr(bench, "_ENV_KW", {"n_links": 2})
    bench._vector_steps_per_s(4, 2)
    bench._vector_noisy_steps_per_s(4, 2)
    bench._vector_episodes_steps_per_s(4, 30.0)
    bench._tether_single_steps_per_s(1, 30.0)
    assert seen and all(n == 2 for n in seen), seen
