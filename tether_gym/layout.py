"""Every packed row's columns, declared once: one idea for all of them.

The compiled kernels keep each system's state and results in flat float rows (the physics'
aux and diagnostic rows, the integrators' result row, a task's parameter, episode and info
rows). A row is a :class:`Layout`: an ordered run of :class:`Field` s with names, units and
widths, starting at column ``start`` (a task's own block starts where the common one ends,
see :meth:`Layout.after`). Everything else is derived from the declaration: the index
constants (:meth:`Layout.constants`, checked by :meth:`Layout.indices` where a module unpacks
them into names), the row lengths, the info keys and their order, and the tables in the
docstrings and the docs (:meth:`Layout.table`). Pure Python: no numba, no Gymnasium.

The declarations live beside the code that owns the quantities: :mod:`tether_gym.physics.layout`
(aux, diagnostic and result rows), :mod:`tether_gym.tasks.kernel` (the common task rows) and
each task's module (its own columns).
"""

from __future__ import annotations

from dataclasses import dataclass

WIDTHS = ("1", "N", "N+1")
"""A field's width: one column, one per link (N), or one per hinge (N + 1 for N links)."""

KINDS = ("float", "bool")
"""A field's kind: a float, or a flag stored as 1.0 / 0.0 (reported as ``np.bool_`` in info)."""


@dataclass(frozen=True)
class Field:
    """One column (or run of columns) of a packed row.

    Attributes:
        name: the column's name, an identifier (an info key as is; the index constant is the
            layout's prefix + NAME.upper()).
        unit: its unit ("" for a flag, a count or a ratio).
        doc: what it holds.
        width: "1", "N" for one value per link or "N+1" for one per hinge (N links).
        kind: "float" or "bool".
        low, high: for an observation component, its bounds after scaling (None: none).
        scale: for an observation component, what it is divided by (value = quantity /
            scale), in words.
        reset: for an info column, whether a reset reports it (else only a step does).
        attr: the :class:`~tether_gym.physics.state.Diagnostics` attribute it mirrors (None:
            none).
        column: that attribute's column (for (B, 2) attributes), else None.
    """

    name: str
    unit: str = ""
    doc: str = ""
    width: str = "1"
    kind: str = "float"
    reset: bool = False
    attr: str | None = None
    column: int | None = None
    low: float | None = None
    high: float | None = None
    scale: str = "1"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"a column name must be an identifier, got {self.name!r}")
        if self.kind not in KINDS:
            raise ValueError(f"column {self.name}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.width not in WIDTHS:
            raise ValueError(
                f"column {self.name}: width must be one of {WIDTHS}, got {self.width!r}"
            )

    def size(self, n_links: int) -> int:
        """Number of columns for N links."""
        return {"1": 1, "N": n_links, "N+1": n_links + 1}[self.width]

    def span(self) -> tuple[int, int]:
        """(columns, columns per link): the width as 1, N or N + 1 is a + b N."""
        return {"1": (1, 0), "N": (0, 1), "N+1": (1, 1)}[self.width]


def col(name: str, unit: str = "", doc: str = "", **kw) -> Field:
    """Shorthand for :class:`Field` (a task's columns read as a table)."""
    return Field(name, unit, doc, **kw)


@dataclass(frozen=True)
class Layout:
    """An ordered run of fields starting at column ``start`` of its row. The per-hinge runs
    ("N+1") come last (so the fixed-width fields' columns do not depend on N); per-link runs
    ("N", the observation's) may sit anywhere, the columns after them then depend on N."""

    title: str
    prefix: str
    fields: tuple[Field, ...] = ()
    start: int = 0

    def __post_init__(self) -> None:
        names = [f.name for f in self.fields]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"{self.title}: duplicate columns {dup}")
        seen_variable = False
        for f in self.fields:
            if f.width == "1" and seen_variable:
                raise ValueError(f"{self.title}: fixed-width field {f.name} after a hinge field")
            seen_variable = seen_variable or f.width == "N+1"

    @property
    def names(self) -> tuple[str, ...]:
        """The fields' names, in order."""
        return tuple(f.name for f in self.fields)

    @property
    def fixed(self) -> bool:
        """Whether every field is one column wide (the row's length does not depend on N)."""
        return all(f.width == "1" for f in self.fields)

    def size(self, n_links: int = 0) -> int:
        """Number of columns of the layout for N links."""
        return sum(f.size(n_links) for f in self.fields)

    @property
    def end(self) -> int:
        """The first column after a fixed-width layout (where a following block starts)."""
        if not self.fixed:
            raise ValueError(f"{self.title}: its end depends on N (use size(n_links))")
        return self.start + len(self.fields)

    def offset(self, name: str, n_links: int = 0) -> int:
        """The row column where field ``name`` starts, for N links."""
        at = self.start
        for f in self.fields:
            if f.name == name:
                return at
            at += f.size(n_links)
        raise KeyError(f"{self.title} has no column {name!r}")

    def index(self, name: str) -> int:
        """The row column of a field whose column does not depend on N."""
        if name not in self._leading():
            raise KeyError(f"{self.title}: the column of {name!r} depends on N (use offset)")
        return self.offset(name)

    def _leading(self) -> tuple[str, ...]:
        """The fixed-width fields before any variable-width one (their columns fixed)."""
        names = []
        for f in self.fields:
            if f.width != "1":
                break
            names.append(f.name)
        return tuple(names)

    def indices(self, *names: str) -> tuple[int, ...]:
        """The columns of the fixed-width fields that do not depend on N, which must be named
        in their declared order (so that constants unpacked from this cannot drift from the
        declaration)."""
        fixed = self._leading()
        if tuple(names) != fixed:
            raise ValueError(f"{self.title}: expected the columns {list(fixed)}, got {names}")
        return tuple(range(self.start, self.start + len(fixed)))

    def constants(self) -> dict[str, int]:
        """``{PREFIX + NAME.upper(): column}`` of the fields whose column does not depend on N."""
        return {self.prefix + name.upper(): self.offset(name) for name in self._leading()}

    def spans(self) -> list[tuple[Field, str]]:
        """Each field with its columns as the docs write them: "4", "4+3N", "4 .. 3+N"."""
        out = []
        a, b = self.start, 0  # the next column is a + b N
        for f in self.fields:
            da, db = f.span()
            first = _expr(a, b)
            last = _expr(a + da - 1, b + db)
            out.append((f, first if (da, db) == (1, 0) else f"{first} .. {last}"))
            a, b = a + da, b + db
        return out

    def after(self, title: str, prefix: str, *fields: Field) -> Layout:
        """A fixed-width block of ``fields`` that starts where this one ends."""
        return Layout(title, prefix, tuple(fields), self.end)

    def table(self, constant: bool = False) -> str:
        """The layout as a markdown table (for docstrings and docs): each field's column, its
        name (or, with ``constant``, its index constant), unit and meaning."""
        lines = ["| column | name | unit | what |", "| --- | --- | --- | --- |"]
        for f, at in self.spans():
            name = f"{self.prefix}{f.name.upper()}" if constant else f.name
            width = "" if f.width == "1" else f" ({f.width} values)"
            lines.append(f"| {at} | `{name}` | {f.unit} | {f.doc}{width} |")
        return "\n".join(lines)


def _expr(a: int, b: int) -> str:
    """a + b N as docs write it: "4", "N", "3+2N", "N-1"."""
    if b == 0:
        return str(a)
    n = "N" if b == 1 else f"{b}N"
    if a == 0:
        return n
    return f"{a}+{n}" if a > 0 else f"{n}{a}"
