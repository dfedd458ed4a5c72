"""The controller tuner: its CMA-ES optimises, its parameter map is a bijection onto valid
controllers, and a tiny tuning run is at least as good as its start on its own seeds."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.evaluation import run_episodes
from agents.rule_based import TensionLimited

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "tune_controller.py"


@pytest.fixture(scope="module")
def tuner():
    spec = importlib.util.spec_from_file_location("tune_controller", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tune_controller"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_cma_es_finds_the_maximum_of_a_quadratic(tuner):
    target = np.array([0.2, 0.7, 0.9])
    hist = tuner.cma_es(
        lambda x: -np.sum((x - target) ** 2, axis=1), np.full(3, 0.5), 0.2, 8, 40, seed=1
    )
    x, f = hist[-1]
    assert np.abs(x[np.argmax(f)] - target).max() < 0.02
    assert max(h[1].max() for h in hist[-5:]) > max(h[1].max() for h in hist[:2])


@pytest.mark.parametrize("task", ["deploy", "retrieve"])
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_unit_cube_maps_onto_valid_controllers(tuner, task, data):
    d = len(tuner.PARAMS[task])
    x = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=d, max_size=d)))
    params = tuner.to_params(task, x)
    TensionLimited(task, **params)  # valid: raises otherwise
    np.testing.assert_allclose(tuner.to_unit(task, params), x, atol=2e-3)


def test_defaults_are_the_start(tuner):
    assert tuner.defaults("deploy") == {"set_fraction": 0.6, "band": 0.15, "cruise_mps": 10.0}
    np.testing.assert_allclose(
        tuner.to_params("retrieve", tuner.to_unit("retrieve", tuner.defaults("retrieve")))[
            "reel_in_mps"
        ],
        2.0,
    )


def test_iqm_is_the_trimmed_mean(tuner):
    scipy_stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(0)
    for n in (1, 4, 7, 10, 33):
        v = rng.normal(size=n)
        assert tuner.iqm(v) == pytest.approx(scipy_stats.trim_mean(v, 0.25))


def test_population_rows_are_each_candidates_own(tuner):
    """The batched population gives row block k to candidate k (the same as alone)."""
    cands = [{"set_fraction": 0.5, "band": 0.1, "cruise_mps": c} for c in (4.0, 12.0)]
    pop = tuner._Population("deploy", cands, 3)
    obs = np.random.default_rng(2).uniform(0, 1, (6, len(pop.obs_names))).astype(np.float32)
    got = pop.act_batch(obs)
    for k, c in enumerate(cands):
        np.testing.assert_array_equal(
            got[3 * k : 3 * k + 3], TensionLimited("deploy", **c).act_batch(obs[3 * k : 3 * k + 3])
        )


def test_tiny_tuning_run_is_no_worse_than_its_start(tuner):
    env = {"max_episode_s": 1500.0}
    start = {"set_fraction": 0.6, "band": 0.15, "cruise_mps": 4.0}  # a slow launch: room to gain
    res = tuner.tune(
        "deploy", n_seeds=2, popsize=4, generations=2, seed=0, env_kwargs=env, start=start,
        percentiles=[90.0],
    )  # fmt: skip
    assert res["budget"]["candidates"] == 1 + 4 * 2
    assert res["budget"]["episodes_per_candidate"] == 2
    seeds = tuner.split_seeds("train", 2)

    def mean_return(params):
        eps = run_episodes(
            lambda: TensionLimited("deploy", **params),
            "deploy",
            90.0,
            seeds,
            {"gusts": True, **env},
        )
        return float(np.mean([e["return"] for e in eps]))

    found, began = mean_return(res["params"]), mean_return(start)
    assert found == pytest.approx(res["train"]["objective"], abs=1e-3)
    assert began == pytest.approx(res["start"]["objective"], abs=1e-3)
    assert found >= began
    assert found > began + 0.1  # from a slow launch, eight candidates find a faster one
