"""Rendering: rgb_array frames, and no matplotlib (let alone a pyplot figure) without a mode."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

DEPLOY = "tether_gym/Deploy-v2"
FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def check_frame(frame, where: str) -> None:
    assert isinstance(frame, np.ndarray), f"{where}: frame is {type(frame)}"
    assert frame.dtype == np.uint8, f"{where}: dtype {frame.dtype}"
    assert frame.ndim == 3 and frame.shape[2] == 3, f"{where}: shape {frame.shape}"
    assert frame.shape[0] >= 100 and frame.shape[1] >= 100, f"{where}: shape {frame.shape}"
    colours = np.unique(frame.reshape(-1, 3), axis=0).shape[0]
    assert colours > 5, f"{where}: only {colours} distinct colours"
    assert frame.min() != frame.max(), f"{where}: frame is a single value {frame.min()}"


@pytest.mark.parametrize("env_id", [DEPLOY, "tether_gym/Retrieve-v2"])
def test_rgb_array_frames(env_id):
    import matplotlib.pyplot as plt

    figs_before = plt.get_fignums()
    env = gym.make(env_id, render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    first = env.render()
    check_frame(first, "after reset")
    for _ in range(3):
        env.step(np.array([1.0, -1.0], np.float32))
    later = env.render()
    check_frame(later, "after 3 steps")
    assert later.shape == first.shape, f"frame size changed: {first.shape} -> {later.shape}"
    assert not np.array_equal(first, later), "the frame did not change as the system moved"
    assert plt.get_fignums() == figs_before, "rgb_array rendering created a pyplot figure"
    env.close()


def test_native_vector_env_renders_a_frame_per_sub_env():
    """As Gymnasium's vector envs: a tuple of frames, frame i the one of a single env played
    with the same seed (the two draw different wind percentiles, so different backgrounds)."""
    options = {**FAST, "wind_percentile": (75, 95)}
    vec = gym.make_vec(
        DEPLOY,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
        **options,
    )
    singles = [gym.make(DEPLOY, render_mode="rgb_array", **options) for _ in range(2)]
    _, info = vec.reset(seed=0)
    assert info["wind_percentile"][0] != info["wind_percentile"][1], info["wind_percentile"]
    for i, env in enumerate(singles):
        env.reset(seed=i)
    for step in range(2):
        frames = vec.render()
        assert isinstance(frames, tuple) and len(frames) == 2, type(frames)
        for i, (frame, env) in enumerate(zip(frames, singles, strict=True)):
            check_frame(frame, f"vector env, sub-env {i}")
            np.testing.assert_array_equal(frame, env.render(), err_msg=f"step {step} env {i}")
        actions = np.array([[1.0, -1.0], [0.5, -1.0]], np.float32)
        vec.step(actions)
        for env, a in zip(singles, actions, strict=True):
            env.step(a)
    vec.close()
    for env in singles:
        env.close()


def test_no_render_mode_returns_none_without_a_figure():
    import matplotlib.pyplot as plt

    figs_before = plt.get_fignums()
    env = gym.make(DEPLOY, **FAST)
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None
    assert plt.get_fignums() == figs_before, "render() without a mode created a pyplot figure"
    env.close()


def test_no_render_mode_never_imports_matplotlib(tmp_path):
    code = (
        "import sys, warnings\n"
        "import numpy as np\n"
        "import gymnasium as gym\n"
        "import tether_gym\n"
        "env = gym.make('tether_gym/Deploy-v2', max_episode_s=30, initial_cable_length_m=5000)\n"
        "env.reset(seed=0)\n"
        "env.step(np.array([0.5, -1.0], np.float32))\n"
        "with warnings.catch_warnings():\n"
        "    warnings.simplefilter('ignore')\n"
        "    assert env.unwrapped.render() is None\n"
        "vec = gym.make_vec('tether_gym/Deploy-v2', num_envs=2, "
        "vectorization_mode='vector_entry_point', max_episode_s=30, "
        "initial_cable_length_m=5000)\n"
        "vec.reset(seed=0)\n"
        "assert vec.render() is None\n"
        "env.close(); vec.close()\n"
        "print('pyplot' if 'matplotlib.pyplot' in sys.modules else 'no-pyplot')\n"
        "print('matplotlib' if 'matplotlib' in sys.modules else 'no-matplotlib')\n"
    )
    import os
    from pathlib import Path

    import tether_gym

    # Run the checkout under test (from tmp_path the editable install's may be another one).
    root = str(Path(tether_gym.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    code += "print(tether_gym.__file__)\n"
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, f"stdout:{proc.stdout}\nstderr:{proc.stderr}"
    assert proc.stdout.strip().splitlines()[-1] == tether_gym.__file__, proc.stdout
    assert "no-pyplot" in proc.stdout, f"matplotlib.pyplot was imported: {proc.stdout}"
    assert "no-matplotlib" in proc.stdout, f"matplotlib was imported: {proc.stdout}"


def test_reused_renderer_draws_the_frames_a_fresh_one_draws():
    """The renderer blits onto cached backgrounds: alternating systems with different winds
    and main-plot limits (a retrieval on the full cable in a 99-percentile wind is far
    downrange) must give, pixel for pixel, the frames of a renderer drawing each one first."""
    from tether_gym.envs.render import Renderer

    def args(env):
        t = env.unwrapped.task
        return (
            t.last_diag,
            0,
            t.sim.wind_profile(int(t.state.wind_index[0])),
            t.config.dynamic_pressure_limit_pa,
            float(t.helium0[0]),
            t.sim.cfg.balloon.design_radius_m,
        )

    deploy = gym.make(DEPLOY, **FAST)
    retrieve = gym.make("tether_gym/Retrieve-v2", wind_percentile=99.0)
    deploy.reset(seed=0)
    retrieve.reset(seed=0)
    assert args(retrieve)[0].balloon_position[0, 0] / 0.3048 > 50_000.0, "limits not grown"
    reused = Renderer()
    for step in range(3):
        for env in (deploy, retrieve, deploy):
            frame = reused.frame(*args(env))
            np.testing.assert_array_equal(frame, Renderer().frame(*args(env)), err_msg=f"{step}")
        deploy.step(np.array([1.0, -1.0], np.float32))
        retrieve.step(np.array([-1.0, 0.5], np.float32))
    deploy.close()
    retrieve.close()


def test_human_mode_without_a_display_never_waits(monkeypatch):
    """No display: nothing is drawn and no step waits the frame interval (it paused 0.1 s a
    step drawing nowhere). No warning either: Gymnasium's env checker builds the env in every
    render mode and must stay quiet headless."""
    import time

    import matplotlib

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    env = gym.make("tether_gym/Deploy-v2", render_mode="human")
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(5):
        env.step(env.action_space.sample())
    assert time.perf_counter() - t0 < 0.4 and env.render() is None
    env.close()


def test_a_drifting_wind_reuses_the_background():
    """Station's wind drifts between percentiles every step: the background (axes, ticks) is
    drawn per axis range, not per wind profile, so 30 frames draw at most a couple."""
    env = gym.make("tether_gym/Station-v2", render_mode="rgb_array")
    env.reset(seed=0)
    renderer = None
    profiles = set()
    for _ in range(30):
        env.step(np.array([0.0, -1.0], np.float32))
        check_frame(env.render(), "station")
        renderer = env.unwrapped._renderer
        t = env.unwrapped.task
        profiles.add(id(t.sim.wind_profile(int(t.state.wind_index[0]))))
    assert len(profiles) > 3, f"the wind did not drift ({len(profiles)} profiles): no test"
    assert len(renderer._backgrounds) <= 2, f"{len(renderer._backgrounds)} backgrounds drawn"
    env.close()


def test_the_inset_shows_the_balloon_grow():
    """The inset is drawn to the design radius's scale: the balloon's circle grows with its
    volume as it rises (to a fixed 3-radius view it looked the same size at every altitude)."""
    env = gym.make(DEPLOY, render_mode="rgb_array")
    env.reset(seed=0)
    sizes = []
    for _ in range(3):
        for _ in range(40):
            env.step(np.array([1.0, -1.0], np.float32))
        env.render()
        sizes.append(env.unwrapped._renderer._circle.get_radius())
    assert sizes[0] < sizes[1] < sizes[2] <= 1.0, sizes
    env.close()
