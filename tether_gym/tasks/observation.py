"""The observation every task returns: its components, their scales and bounds, and their
names (one declaration, :data:`OBSERVATION`, for the compiled writer's order, the spaces and
the docs)."""

from __future__ import annotations

import numpy as np

from tether_gym.layout import Field, Layout

OBS_CLIP = 1e6
"""The observation's components are clipped to [-OBS_CLIP, OBS_CLIP] (NaN reads 0)."""


def _obs(name, doc, low, high, unit="", scale="1", width="1") -> Field:
    return Field(name, unit, doc, width=width, low=low, high=high, scale=scale)


C = OBS_CLIP
OBSERVATION = Layout(
    "observation",
    "O_",
    (
        _obs("altitude", "balloon altitude", -C, C, "m", "30,480 (the target float altitude)"),
        _obs("downrange", "balloon downrange distance", -C, C, "m", "30,480"),
        _obs("velocity_x", "balloon horizontal velocity", -C, C, "m/s", "20"),
        _obs("velocity_z", "balloon vertical velocity", -C, C, "m/s", "20"),
        _obs("sin_phi", "sin of each link angle (winch first)", -1.0, 1.0, width="N"),
        _obs("cos_phi", "cos of each link angle", -1.0, 1.0, width="N"),
        _obs("phi_rate", "link angular rates", -C, C, "rad/s", "0.01", width="N"),
        _obs("cable_length", "deployed cable length", 0.0, 1.0, "m", "drum capacity (32.7 km)"),
        _obs("winch_rate", "applied winch rate", -1.0, 1.0, "m/s", "15"),
        _obs("tension_ratio_winch", "tension / local strength at the winch", 0.0, C),
        _obs("tension_ratio_worst", "tension / local strength at the worst hinge", 0.0, C),
        _obs(
            "dynamic_pressure",
            "dynamic pressure on the balloon",
            0.0,
            C,
            "Pa",
            "``dynamic_pressure_limit_pa``",
        ),
        _obs("helium_left", "helium left / helium at the start", 0.0, 1.0),  # the valve only vents
        _obs("lift_margin", "lift margin: (net lift - deployed cable weight) / net lift", -C, 1.0),
        _obs("wind_speed", "wind speed at the balloon", -C, C, "m/s", "50"),
        _obs("time_left", "time left / time limit", 0.0, 1.0),
        _obs("n_links", "number of links", 0.0, 5.0, scale="10"),
    ),
)
"""The observation's layout, declared once (every task shares it; the compiled
``kernel._observe`` writes it): names, bounds, ``obs_dim`` and the docs' table derive from it."""
OBS_WIND_PERCENTILE = _obs(
    "wind_percentile",
    "wind percentile (only with ``observe_wind_percentile``)",
    0.0,
    1.0,
    scale="(p - 50) / 49",
)
"""The optional component of ``observe_wind_percentile``, after the common ones."""
OBS_GOAL = _obs(
    "goal_offset",
    "altitude above the goal altitude (``info['goal_altitude_m']``; only with ``observe_goal``: "
    "the last component, 14+3N without the percentile)",
    -C,
    C,
    "m",
    "30,480",
)
"""The optional last component (``observe_goal``): where the balloon is relative to the
task's goal (Station: the station altitude; Deploy: the target, or the station where the
wind does not allow the target), which otherwise only ``info`` tells."""


def forecast_field(lead_h: float) -> Field:
    """The component of one lead of ``observe_forecast_h``, ``forecast_<lead>h``."""
    from tether_gym.tasks.forecast import lead_name

    return _obs(
        lead_name(lead_h),
        "forecast wind percentile L hours ahead (only with ``observe_forecast_h``, one "
        "component per lead, after the goal offset; see ``forecast_error``)",
        0.0,
        1.0,
        scale="(p - 50) / 49",
    )


def _layout(
    observe_wind_percentile: bool,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] = (),
) -> Layout:
    extra = (OBS_WIND_PERCENTILE,) if observe_wind_percentile else ()
    extra += (OBS_GOAL,) if observe_goal else ()
    extra += tuple(forecast_field(h) for h in observe_forecast_h)
    return Layout(OBSERVATION.title, OBSERVATION.prefix, OBSERVATION.fields + extra)


def observation_table() -> str:
    """The observation as the environments' docstring table (Num, Observation, Unit, Scale)."""
    lines = [
        "| Num | Observation | Unit | Scale (value = quantity / scale) |",
        "|-----|-------------|------|-------|",
    ]
    for f, at in _layout(True, True, (1.0,)).spans():
        if f.name.startswith("forecast_"):  # one per lead: the generic row
            at = f"{at} ..."
        lines.append(f"| {at} | {f.doc} | {f.unit or '-'} | {f.scale} |")
    return "\n".join(lines)


def observation_names(
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] = (),
) -> list[str]:
    """Names of the observation's components, in order (see the environments' table)."""
    names: list[str] = []
    for f in _layout(observe_wind_percentile, observe_goal, observe_forecast_h).fields:
        names += [f"{f.name}_{i + 1}" for i in range(n_links)] if f.width == "N" else [f.name]
    return names


def observation_dim(
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] = (),
) -> int:
    """The observation's length: 14 + 3 N, +1 with the percentile, +1 with the goal, +1 per
    forecast lead."""
    return len(
        observation_names(n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
    )


def observation_bounds(
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of the observation (see the environments' table): the
    quantity's own bounds where it has them, else the clip +-OBS_CLIP."""
    bounds: list[tuple[float, float]] = []
    for f in _layout(observe_wind_percentile, observe_goal, observe_forecast_h).fields:
        bounds += [(f.low, f.high)] * f.size(n_links)
    lo, hi = np.array(bounds, dtype=np.float32).T
    return lo.copy(), hi.copy()
