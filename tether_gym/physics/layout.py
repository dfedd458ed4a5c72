"""The packed arrays' layouts, declared once.

The compiled kernels keep each system's state and results in flat float rows. Their columns
are declared here (as :class:`tether_gym.layout.Layout` s, the one idea of a packed row);
the index constants of
:mod:`tether_gym.physics.diagnostics` (``A_*``, ``D_*``), the row lengths, the conversion of a
diagnostic row to and from :class:`~tether_gym.physics.state.Diagnostics` and the tables in
the docs are all derived from these declarations.

* ``AUX``: the bookkeeping beside the state y = (psi, psi_dot, L, L_dot, helium).
* ``DIAG``: what a step reports, one row per system.
* ``RES``: what an integrator's step reports to the step driver.
* ``CARRY``: the fixed part of the integrator's memory (the rest is laid out by
  ``carry.carry_offsets``).
"""

from __future__ import annotations

from tether_gym.layout import Field, Layout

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
            "ratio_max", "", "largest tension/strength at the hinges now", attr="tension_ratio_max"
        ),
        Field("peak", "", "largest tension/strength during the step", attr="tension_ratio_peak"),
        Field("slack", "", "1: out of lift in the step (grounded, slack), no break", attr="slack"),
        Field("broken", "", "1: tension reached strength during the step", attr="broken"),
        Field(
            "grounded",
            "",
            "1: the cable lay on the ground at the winch in the step",
            attr="cable_grounded",
        ),
        Field("nsub", "", "integrator steps of the step", attr="substeps"),
        Field("accel", "m/s^2", "winch acceleration at the end", attr="winch_acceleration"),
        Field("vent_rate", "kg/s", "mean valve rate over the step", attr="vent_rate"),
        Field("neval", "", "evaluations of the equations of motion", attr="evaluations"),
        Field("hinge", "N", "tension at each hinge, winch first", "N+1", attr="tensions"),
        Field("strength", "N", "strength at each hinge", "N+1", attr="strengths"),
    ),
)

RES = Layout(
    "integrator result row",
    "R_",
    (
        Field("steps", "", "integrator steps (RK4: sub-steps) of the control step"),
        Field("peak", "", "largest tension/strength at the step's full evaluations"),
        Field("accel", "m/s^2", "winch acceleration at the end"),
        Field("vented", "kg", "helium let out through the valve in the step"),
        Field("failed", "", "1: the step failed (non-finite, a runaway rate, or inaccurate)"),
        Field("ducts", "kg", "helium lost through the ducts at full volume in the step"),
        Field("drag_rate", "1/s", "largest drag damping rate at the end (RK4; -1: not kept)"),
        Field("evals", "", "evaluations of the equations of motion (-1: not counted)"),
        Field("slack", "", "1: out of lift at a full evaluation of the step"),
        Field("grounded", "", "1: the cable on the ground at the winch at one"),
    ),
)
"""What an integrator's step reports to the step driver (advance_into), one row per call."""

CARRY = Layout(
    "carry row (fixed part)",
    "C_",
    (
        Field("valid", "", "1: the kept full evaluation is that of the kept state"),
        Field("gustf", "", "the gust factor of the kept evaluation"),
        Field("drag", "1/s", "the kept state's drag rate"),
        Field("accel", "m/s^2", "the winch acceleration of the kept evaluation"),
        Field("jvalid", "", "1: the kept Jacobian blocks are valid"),
        Field("jlen", "m", "the cable length at which the Jacobian was computed"),
        Field("jage", "", "steps since the Jacobian was computed"),
        Field("y", "", "the kept packed state starts here (then the evaluation, the Jacobian)"),
    ),
)
"""The integrator's memory between steps; the variable part is laid out by carry_offsets."""

__doc__ += "\n\nAUX:\n\n" + AUX.table(True) + "\n\nDIAG:\n\n" + DIAG.table(True)
__doc__ += "\n\nRES:\n\n" + RES.table(True) + "\n\nCARRY:\n\n" + CARRY.table(True) + "\n"
