"""The packed arrays' layouts, declared once.

The compiled kernels keep each system's state and results in flat float rows. Their columns
are declared here, with names, units and widths; the index constants of
:mod:`tether_gym.physics.diagnostics` (``A_*``, ``D_*``), the row lengths, the conversion of a
diagnostic row to and from :class:`~tether_gym.physics.state.Diagnostics` and the tables in
the docs are all derived from these declarations.

* ``AUX``: the bookkeeping beside the state y = (psi, psi_dot, L, L_dot, helium).
* ``DIAG``: what a step reports, one row per system.
(The carry row, the integrator's memory, is laid out by ``carry.carry_offsets``.)
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """One column (or run of columns) of a packed row.

    Attributes:
        name: the column's name (the index constant is the layout's prefix + NAME.upper()).
        unit: its unit ("" for a flag or a count).
        doc: what it holds.
        width: "1", or "N+1" for one value per hinge (N links).
        attr: the Diagnostics attribute it mirrors (None: none).
        column: the attribute's column (for (B, 2) attributes), else None.
    """

    name: str
    unit: str
    doc: str
    width: str = "1"
    attr: str | None = None
    column: int | None = None

    def size(self, n_links: int) -> int:
        """Number of columns for N links."""
        return 1 if self.width == "1" else n_links + 1


@dataclass(frozen=True)
class Layout:
    """An ordered set of fields; the fixed-width ones come first."""

    title: str
    prefix: str
    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        seen_variable = False
        for f in self.fields:
            if f.width not in ("1", "N+1"):
                raise ValueError(f"{self.title}: field {f.name} has width {f.width!r}")
            if f.width == "1" and seen_variable:
                raise ValueError(f"{self.title}: fixed-width field {f.name} after a hinge field")
            seen_variable = seen_variable or f.width != "1"

    def offset(self, name: str, n_links: int = 0) -> int:
        """The first column of field ``name`` for N links."""
        at = 0
        for f in self.fields:
            if f.name == name:
                return at
            at += f.size(n_links)
        raise KeyError(f"{self.title} has no field {name!r}")

    def size(self, n_links: int) -> int:
        """Row length for N links."""
        return sum(f.size(n_links) for f in self.fields)

    def indices(self, *names: str) -> tuple[int, ...]:
        """The columns of the fixed-width fields, which must be named in their declared order
        (so that constants unpacked from this cannot drift from the declaration)."""
        fixed = [f.name for f in self.fields if f.width == "1"]
        if list(names) != fixed:
            raise ValueError(f"{self.title}: expected the fields {fixed}, got {list(names)}")
        return tuple(range(len(fixed)))

    def table(self) -> str:
        """The layout as a markdown table (for docs)."""
        lines = ["| column | name | unit | what |", "| --- | --- | --- | --- |"]
        fixed = sum(1 for f in self.fields if f.width == "1")
        hinge_runs = 0
        for i, f in enumerate(self.fields):
            if f.width == "1":
                at = str(i)
            else:
                at = f"{fixed} + {hinge_runs} (N+1)" if hinge_runs else str(fixed)
                hinge_runs += 1
            width = "" if f.width == "1" else f" ({f.width} values)"
            lines.append(f"| {at} | `{self.prefix}{f.name.upper()}` | {f.unit} | {f.doc}{width} |")
        return "\n".join(lines)


AUX = Layout(
    "aux row",
    "A_",
    (
        Field("time", "s", "simulated time"),
        Field("valve", "kg", "helium let out through the valve so far"),
        Field("ducts", "kg", "helium lost through the ducts at full volume so far"),
        Field("diverged", "", "1 when the integration failed (the system is frozen)"),
    ),
)

DIAG = Layout(
    "diagnostic row",
    "D_",
    (
        Field("x", "m", "balloon downrange", attr="balloon_position", column=0),
        Field("z", "m", "balloon altitude (its centre)", attr="balloon_position", column=1),
        Field("vx", "m/s", "balloon horizontal velocity", attr="balloon_velocity", column=0),
        Field("vz", "m/s", "balloon vertical velocity", attr="balloon_velocity", column=1),
        Field("q", "Pa", "dynamic pressure on the balloon", attr="dynamic_pressure"),
        Field("wind", "m/s", "wind speed at the balloon", attr="wind_speed"),
        Field("net_lift", "N", "buoyancy minus the balloon's weight", attr="net_lift"),
        Field("cable_mass", "kg", "deployed cable mass", attr="cable_mass_deployed"),
        Field(
            "ratio_max", "", "largest tension/strength at the hinges now", "1", "tension_ratio_max"
        ),
        Field("peak", "", "largest tension/strength during the step", "1", "tension_ratio_peak"),
        Field("slack", "", "1: out of lift in the step (grounded, slack), no break", "1", "slack"),
        Field("broken", "", "1: tension reached strength during the step", "1", "broken"),
        Field(
            "grounded",
            "",
            "1: the cable lay on the ground at the winch in the step",
            "1",
            "cable_grounded",
        ),
        Field("nsub", "", "integrator steps of the step", attr="substeps"),
        Field("accel", "m/s^2", "winch acceleration at the end", attr="winch_acceleration"),
        Field("vent_rate", "kg/s", "mean valve rate over the step", attr="vent_rate"),
        Field("neval", "", "evaluations of the equations of motion", attr="evaluations"),
        Field("hinge", "N", "tension at each hinge, winch first", "N+1", attr="tensions"),
        Field("strength", "N", "strength at each hinge", "N+1", attr="strengths"),
    ),
)

__doc__ += "\n\nAUX:\n\n" + AUX.table() + "\n\nDIAG:\n\n" + DIAG.table() + "\n"
