"""Named columns of the tasks' packed rows, declared once (pure Python, no numba).

A task's compiled functions read three packed float rows besides the physics' own: the task
parameter vector ``tp`` (constants of the episode: weights, thresholds, the goal), the episode
bookkeeping row ``e`` (what the episode has accumulated) and the info row (what ``info``
reports). Each is a run of :class:`Column` s in a :class:`Block`: the common block declared by
:mod:`tether_gym.tasks.kernel`, then the task's own, which starts where the common one ends.
The index constants, the info keys and their order, the row lengths and the docs' tables are
all derived from these declarations (as :mod:`tether_gym.physics.layout` does for the physics).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    """One column of a packed row.

    Attributes:
        name: the column's name (an info key as is; the index constant is the block's prefix
            + NAME.upper()).
        unit: its unit ("" for a flag, a count or a ratio).
        doc: what it holds.
        kind: "float" or "bool" (an info flag: reported as ``np.bool_``, stored as 1.0/0.0).
        reset: for an info column, whether a reset reports it (else only a step does).
    """

    name: str
    unit: str = ""
    doc: str = ""
    kind: str = "float"
    reset: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"a column name must be an identifier, got {self.name!r}")
        if self.kind not in ("float", "bool"):
            raise ValueError(f"column {self.name}: kind must be 'float' or 'bool'")


def col(name: str, unit: str = "", doc: str = "", **kw) -> Column:
    """Shorthand for :class:`Column`."""
    return Column(name, unit, doc, **kw)


@dataclass(frozen=True)
class Block:
    """An ordered run of columns starting at column ``start`` of its row."""

    title: str
    prefix: str
    columns: tuple[Column, ...] = ()
    start: int = 0

    def __post_init__(self) -> None:
        names = [c.name for c in self.columns]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"{self.title}: duplicate columns {dup}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.columns)

    @property
    def size(self) -> int:
        return len(self.columns)

    @property
    def end(self) -> int:
        """The first column after the block (where a following block starts)."""
        return self.start + len(self.columns)

    def index(self, name: str) -> int:
        """The row column of ``name``."""
        try:
            return self.start + self.names.index(name)
        except ValueError:
            raise KeyError(f"{self.title} has no column {name!r}") from None

    def indices(self, *names: str) -> tuple[int, ...]:
        """The columns of all fields, which must be named in their declared order (so that
        constants unpacked from this cannot drift from the declaration)."""
        if tuple(names) != self.names:
            raise ValueError(f"{self.title}: expected the columns {list(self.names)}, got {names}")
        return tuple(range(self.start, self.end))

    def after(self, title: str, prefix: str, *columns: Column) -> Block:
        """A block of ``columns`` that starts where this one ends."""
        return Block(title, prefix, tuple(columns), self.end)

    def table(self) -> str:
        """The block as a markdown table (for docs)."""
        lines = ["| column | name | unit | what |", "| --- | --- | --- | --- |"]
        for i, c in enumerate(self.columns):
            lines.append(f"| {self.start + i} | `{c.name}` | {c.unit} | {c.doc} |")
        return "\n".join(lines)
