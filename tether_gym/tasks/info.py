"""The environments' info row: its common columns (the diagnostics of the state, the step's
reward terms and flags), the two hinge arrays, and the "Info keys" table of the environments'
docstrings and task pages generated from them. The compiled kernels (:mod:`.kernel`) write
the row by these indices; a task's own (step-only) columns follow (its ``TaskSpec.info``)."""

from __future__ import annotations

from tether_gym.layout import Layout, col

INFO = Layout(
    "common info scalars",
    "I_",
    (
        col("altitude_m", "m", "balloon altitude", reset=True),
        col("downrange_m", "m", "balloon downrange distance", reset=True),
        col("cable_length_m", "m", "deployed cable length", reset=True),
        col("tension_winch_n", "N", "tension at the winch", reset=True),
        col("tension_balloon_n", "N", "tension at the balloon", reset=True),
        col("tension_ratio_max", "", "largest tension/strength at the hinges", reset=True),
        col("dynamic_pressure_pa", "Pa", "dynamic pressure on the balloon", reset=True),
        col("helium_mass_kg", "kg", "helium in the balloon", reset=True),
        col("wind_speed_mps", "m/s", "wind speed at the balloon", reset=True),
        col("broken", "", "the cable broke", kind="bool", reset=True),
        col("wind_percentile", "", "the episode's wind percentile (NaN: none)", reset=True),
        col("station_altitude_m", "m", "static equilibrium altitude on the full cable", reset=True),
        col("goal_altitude_m", "m", "the episode's goal altitude", reset=True),
        col("reward_progress", "", "gamma Phi(s') - Phi(s)"),
        col("reward_tension", "", "overload penalty"),
        col("reward_dynamic_pressure", "", "dynamic-pressure penalty"),
        col("reward_helium", "", "helium-vented penalty"),
        col("reward_break", "", "cable-break penalty"),
        col("reward_ground", "", "out-of-lift penalty"),
        col("reward_success", "", "success bonus"),
        col("reward_time", "", "time cost"),
        col("reward_cable_on_ground", "", "cost of a step with the cable on the ground"),
        col("cost", "", "1 when the step's peak ratio reaches cost_threshold"),
        col("is_success", "", "the task succeeded", kind="bool"),
        col("diverged", "", "the integration failed", kind="bool"),
        col("ground_contact", "", "out of lift: balloon down or cable slack", kind="bool"),
        col(
            "cable_on_ground",
            "",
            "the cable lay on the ground at the winch in the step",
            kind="bool",
        ),
        col("winch_rate_mps", "m/s", "winch rate at the end of the step"),
        col("vent_rate_kgps", "kg/s", "mean valve rate over the step"),
        col("tension_ratio_peak", "", "peak tension/strength over the step"),
        col("episode_peak_tension_ratio", "", "peak tension/strength over the episode"),
        col("helium_vented_kg", "kg", "helium let out through the valve so far"),
        col("time_s", "s", "simulated time of the episode"),
        col("station_time_s", "s", "time on station so far"),
    ),
)
"""The info row's common scalars (plus the arrays tensions_n and strengths_n); a task's own
(step-only) follow. The reset ones come first."""

INFO_RESET = tuple(c.name for c in INFO.fields if c.reset)
"""Scalar info entries after a reset (plus the arrays tensions_n and strengths_n)."""
INFO_STEP_ONLY = tuple(c.name for c in INFO.fields if not c.reset)
"""Scalar info entries that only a step reports."""
INFO_SCALARS = INFO.names
INFO_BOOL = frozenset(c.name for c in INFO.fields if c.kind == "bool")
assert INFO_SCALARS == INFO_RESET + INFO_STEP_ONLY  # reset ones first: a reset row's prefix
(
    I_ALTITUDE_M,
    I_DOWNRANGE_M,
    I_CABLE_LENGTH_M,
    I_TENSION_WINCH_N,
    I_TENSION_BALLOON_N,
    I_TENSION_RATIO_MAX,
    I_DYNAMIC_PRESSURE_PA,
    I_HELIUM_MASS_KG,
    I_WIND_SPEED_MPS,
    I_BROKEN,
    I_WIND_PERCENTILE,
    I_STATION_ALTITUDE_M,
    I_GOAL_ALTITUDE_M,
    I_REWARD_PROGRESS,
    I_REWARD_TENSION,
    I_REWARD_DYNAMIC_PRESSURE,
    I_REWARD_HELIUM,
    I_REWARD_BREAK,
    I_REWARD_GROUND,
    I_REWARD_SUCCESS,
    I_REWARD_TIME,
    I_REWARD_CABLE_ON_GROUND,
    I_COST,
    I_IS_SUCCESS,
    I_DIVERGED,
    I_GROUND_CONTACT,
    I_CABLE_ON_GROUND,
    I_WINCH_RATE_MPS,
    I_VENT_RATE_KGPS,
    I_TENSION_RATIO_PEAK,
    I_EPISODE_PEAK_TENSION_RATIO,
    I_HELIUM_VENTED_KG,
    I_TIME_S,
    I_STATION_TIME_S,
) = INFO.indices(*INFO.names)
N_INFO = INFO.size()


INFO_ARRAYS = (
    col("tensions_n", "N", "tension at each hinge, winch to balloon (N + 1 values)"),
    col("strengths_n", "N", "strength at each hinge (N + 1 values)"),
)
"""The info's two arrays (from the diagnostic row's hinge runs), reported after
INFO_ARRAYS_AFTER."""
INFO_ARRAYS_AFTER = "tension_balloon_n"
INFO_DIAGNOSTICS = INFO.names[: INFO.names.index("broken") + 1]
"""The info's diagnostics of the state (altitude .. broken; the arrays come after
INFO_ARRAYS_AFTER)."""


def info_table(own: Layout | None = None) -> str:
    """Every ``info`` key as the environments' docstring table: the common columns, the hinge
    arrays, then a task's own (``own``, step-only); its unit, whether a reset reports it, what."""
    lines = ["| key | unit | at reset | what |", "|-----|------|----------|------|"]
    rows = [(c.name, c.unit, c.reset, c.doc) for c in INFO.fields]
    at = INFO.names.index(INFO_ARRAYS_AFTER) + 1
    rows[at:at] = [(c.name, c.unit, True, c.doc) for c in INFO_ARRAYS]
    rows += [(c.name, c.unit, False, c.doc) for c in (own.fields if own else ())]
    for name, unit, reset, doc in rows:
        lines.append(f"| ``{name}`` | {unit or '-'} | {'yes' if reset else 'no'} | {doc} |")
    return "\n".join(lines)
