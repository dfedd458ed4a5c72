"""The observation every task returns: its components, their scales and bounds, and their
names (one declaration, :data:`OBSERVATION`, for the compiled writer's order, the spaces and
the docs)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OBS_CLIP = 1e6
"""The observation's components are clipped to [-OBS_CLIP, OBS_CLIP] (NaN reads 0)."""


@dataclass(frozen=True)
class ObsField:
    """A run of the observation's components: ``name`` (``name_1`` .. ``name_N`` for a
    per-link run), its width (1 or "N"), its bounds after scaling (the clip where the quantity
    has none), its unit and scale (value = quantity / scale)."""

    name: str
    low: float
    high: float
    unit: str = "-"
    scale: str = "1"
    per_link: bool = False


OBSERVATION = (
    ObsField("altitude", -OBS_CLIP, OBS_CLIP, "m", "30,480 (the target float altitude)"),
    ObsField("downrange", -OBS_CLIP, OBS_CLIP, "m", "30,480"),
    ObsField("velocity_x", -OBS_CLIP, OBS_CLIP, "m/s", "20"),
    ObsField("velocity_z", -OBS_CLIP, OBS_CLIP, "m/s", "20"),
    ObsField("sin_phi", -1.0, 1.0, per_link=True),
    ObsField("cos_phi", -1.0, 1.0, per_link=True),
    ObsField("phi_rate", -OBS_CLIP, OBS_CLIP, "rad/s", "0.01", per_link=True),
    ObsField("cable_length", 0.0, 1.0, "m", "drum capacity (32.7 km)"),
    ObsField("winch_rate", -1.0, 1.0, "m/s", "15"),
    ObsField("tension_ratio_winch", 0.0, OBS_CLIP),
    ObsField("tension_ratio_worst", 0.0, OBS_CLIP),
    ObsField("dynamic_pressure", 0.0, OBS_CLIP, "Pa", "dynamic_pressure_limit_pa"),
    ObsField("helium_left", 0.0, 1.0),  # the valve only vents
    ObsField("lift_margin", -OBS_CLIP, 1.0),
    ObsField("wind_speed", -OBS_CLIP, OBS_CLIP, "m/s", "50"),
    ObsField("time_left", 0.0, 1.0),
    ObsField("n_links", 0.0, 5.0, "-", "10"),
)
"""The observation's layout, declared once (every task shares it; the compiled
``_kernel._observe`` writes it): names, bounds and ``obs_dim`` derive from it."""
OBS_WIND_PERCENTILE = ObsField("wind_percentile", 0.0, 1.0, "-", "(p - 50) / 49")
"""The optional last component (``observe_wind_percentile``)."""


def _obs_fields(observe_wind_percentile: bool) -> tuple[ObsField, ...]:
    return OBSERVATION + ((OBS_WIND_PERCENTILE,) if observe_wind_percentile else ())


def observation_names(n_links: int = 3, observe_wind_percentile: bool = False) -> list[str]:
    """Names of the observation's components, in order (see the environments' table)."""
    names: list[str] = []
    for f in _obs_fields(observe_wind_percentile):
        names += [f"{f.name}_{i + 1}" for i in range(n_links)] if f.per_link else [f.name]
    return names


def observation_dim(n_links: int = 3, observe_wind_percentile: bool = False) -> int:
    """The observation's length: 14 + 3 N (+1 with the percentile)."""
    return len(observation_names(n_links, observe_wind_percentile))


def observation_bounds(
    n_links: int = 3, observe_wind_percentile: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of the observation (see the environments' table): the
    quantity's own bounds where it has them, else the clip +-OBS_CLIP."""
    bounds: list[tuple[float, float]] = []
    for f in _obs_fields(observe_wind_percentile):
        bounds += [(f.low, f.high)] * (n_links if f.per_link else 1)
    lo, hi = np.array(bounds, dtype=np.float32).T
    return lo.copy(), hi.copy()
