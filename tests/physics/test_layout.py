"""The packed layouts are declared once: the kernels' constants follow the declarations."""

from __future__ import annotations

import dataclasses

import pytest

from tether_gym.layout import Field, Layout, col
from tether_gym.physics import diagnostics
from tether_gym.physics.layout import AUX, DIAG


@pytest.mark.parametrize("layout", [AUX, DIAG], ids=["aux", "diag"])
def test_kernel_constants_follow_the_declaration(layout):
    for n in (1, 3, 20):
        for f in layout.fields:
            const = getattr(diagnostics, layout.prefix + f.name.upper(), None)
            if f.width == "1":
                assert const == layout.offset(f.name, n), f.name
            elif const is not None:  # the first hinge field's start does not depend on N
                assert const == layout.offset(f.name, n), f.name
    assert diagnostics.D_HINGE == DIAG.offset("hinge", 3)
    assert diagnostics.D_HINGE + 3 + 1 == DIAG.offset("strength", 3)
    for n in (1, 3, 20):
        assert diagnostics.diag_size(n) == DIAG.size(n) == 17 + 2 * (n + 1)
    assert AUX.size(0) == diagnostics.N_AUX == 4


def test_every_diagnostic_column_names_a_diagnostics_field():
    from tether_gym.physics import Diagnostics

    names = {f.name for f in dataclasses.fields(Diagnostics)}
    for f in DIAG.fields:
        assert f.attr in names, f
    table = DIAG.table(constant=True)
    assert all(f"`D_{f.name.upper()}`" in table for f in DIAG.fields)


def test_constants_cannot_drift():
    with pytest.raises(ValueError, match="expected the columns"):
        AUX.indices("valve", "time", "ducts", "diverged")
    with pytest.raises(ValueError, match="after a hinge field"):
        Layout("bad", "B_", (Field("a", "", "", "N+1"), Field("b", "", "")))


def test_one_layout_idea_for_every_row():
    """The physics' rows and the tasks' rows are one class: a task block starts where the
    common one ends, its constants and its table follow from the declaration."""
    from tether_gym.tasks import kernel

    block = kernel.PARAMS.after("extra", "X_", col("a", "m", "first"), col("b", "", "second"))
    assert isinstance(block, Layout) and isinstance(kernel.INFO, Layout)
    assert block.start == kernel.PARAMS.end == kernel.N_TASK_PARAMS
    assert block.constants() == {"X_A": block.start, "X_B": block.start + 1}
    assert block.indices("a", "b") == (block.start, block.start + 1)
    assert f"| {block.start} | `a` | m | first |" in block.table()
    assert AUX.constants() == {"A_TIME": 0, "A_VALVE": 1, "A_DUCTS": 2, "A_DIVERGED": 3}
    with pytest.raises(ValueError, match="depends on N"):
        DIAG.end  # noqa: B018
    with pytest.raises(ValueError, match="width must be one of"):
        Field("c", width="2N")
    with pytest.raises(ValueError, match="duplicate columns"):
        Layout("dup", "D_", (Field("a"), Field("a")))


def test_columns_after_a_per_link_run_depend_on_n():
    lay = Layout("obs", "O_", (Field("a"), Field("b", width="N"), Field("c")))
    assert [at for _, at in lay.spans()] == ["0", "1 .. N", "1+N"]
    assert lay.offset("c", 3) == 4 and lay.size(3) == 5
    assert lay.constants() == {"O_A": 0}
    with pytest.raises(KeyError, match="depends on N"):
        lay.index("c")
