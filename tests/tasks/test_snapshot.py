"""A row's snapshot (TetherTask.snapshot / restore): restored into another task reset in the
same wind, it steps exactly as the row it was taken from (the planner relies on this), with
the drifting mean wind of Station-v2 too."""

from __future__ import annotations

import numpy as np
import pytest

from tether_gym.tasks.runtime import ROW_STATE, TetherTask


@pytest.mark.parametrize("task", ["deploy", "retrieve", "station"])
def test_a_restored_row_steps_as_the_original(task):
    opts = {"wind_percentile": 90.0, "gusts": False}
    source = TetherTask(2, task=task, **opts)
    source.reset([0, 1], [np.random.default_rng(1), np.random.default_rng(2)], None)
    rng = np.random.default_rng(3)

    def same_draws(rows, step):  # one generator per row, all drawing the same numbers
        return [np.random.default_rng(step) for _ in range(rows)]

    for i in range(5):
        source.step(rng.uniform(-1, 1, (2, 2)), same_draws(2, i))
    snap = source.snapshot(1)
    assert set(snap.arrays) == {name[1:] for name in ROW_STATE}
    model = TetherTask(3, task=task, **opts)
    model.reset([0, 1, 2], [np.random.default_rng(i) for i in range(3)], None)
    model.restore(snap)
    actions = rng.uniform(-1, 1, (4, 2))
    for i, a in enumerate(actions):
        r_src, t_src, _ = source.step(np.array([a, a]), same_draws(2, 10 + i))
        r_mod, t_mod, _ = model.step(np.array([a, a, a]), same_draws(3, 10 + i))
        assert np.array_equal(r_mod, np.full(3, r_src[1]))
        assert np.array_equal(t_mod, np.full(3, t_src[1]))
        assert np.array_equal(model.observe()[2], source.observe()[1])
    # The snapshot is a copy: stepping the source did not change it.
    assert not np.array_equal(snap.arrays["y"], source.snapshot(1).arrays["y"])


def test_a_foreign_snapshot_is_refused_by_name():
    three = TetherTask(1, task="deploy", n_links=3)
    four = TetherTask(1, task="deploy", n_links=4)
    for task in (three, four):
        task.reset([0], [np.random.default_rng(0)], None)
    with pytest.raises(ValueError, match="snap: its y row has shape"):
        four.restore(three.snapshot(0))
    with pytest.raises(TypeError, match="snap must be a RowSnapshot"):
        four.restore({"y": np.zeros(3)})


def test_the_step_state_is_the_tasks_arrays_and_the_tables_follow_the_wind_bank():
    """The compiled step takes (tables, state, actions): the state is the task's own arrays
    (no copy to fall out of step), and the tables are rebuilt when a new wind grows the bank
    (with stale tables a new percentile's system would fly in an old bank)."""
    task = TetherTask(2, task="deploy", wind_percentile=(50.0, 99.0), gusts=False)
    task.reset(
        [0, 1], [np.random.default_rng(0), np.random.default_rng(1)], {"wind_percentile": 50.0}
    )
    state = task._state
    for name in ("y", "aux", "widx", "carry", "diag", "ep", "info", "obs", "cmd", "vent"):
        assert getattr(state, name) is getattr(task, f"_{name}"), name
    # the Python-side rows: the gusts' and the drift's states, the forecast's path and errors
    python_side = {"gust", "drift_p", "drift_p0", "fc_path", "fc_err"}
    assert {name[1:] for name in ROW_STATE} - set(state._fields) == python_side
    before = task.tables()
    assert task.tables() is before  # reused while the bank is unchanged
    rows = before.wtables.shape[0]
    task.reset([1], [np.random.default_rng(2)], {"wind_percentile": 99.0})
    after = task.tables()
    assert after.wtables is task.sim.params.wind_tables
    assert after.wtables.shape[0] == rows + 1
    task.step(np.zeros((2, 2)), [np.random.default_rng(3), np.random.default_rng(4)])
    assert task.info_row(1)["wind_percentile"] == 99.0
