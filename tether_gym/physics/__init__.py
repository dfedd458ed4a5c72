"""Physics core of tether_gym: the link-chain balloon-tether model (no Gymnasium import here).

Public surface::

    from tether_gym.physics import SystemConfig, Simulator, atmosphere
    cfg = SystemConfig.paper(wind_percentile=75, n_links=3)
    sim = Simulator(cfg, batch_size=1)
    state = sim.equilibrium(cable_length=200.0)
    state, diag = sim.step(state, winch_rate=10.0, vent_rate=0.0, dt=10.0)
"""

from tether_gym.physics.atmosphere import AtmosphereState, atmosphere
from tether_gym.physics.balloon import BalloonConfig, balloon_static_force
from tether_gym.physics.simulator import Simulator
from tether_gym.physics.state import Diagnostics, SimState
from tether_gym.physics.system import (
    INTEGRATORS,
    PAPER_FLOAT_ALTITUDE_M,
    SystemConfig,
    WinchConfig,
    designed_tether,
)
from tether_gym.physics.tether import StaticCableSolution, TetherProfile, design_tapered_tether
from tether_gym.physics.wind import GustModel, WindProfile, available_sites

__all__ = [
    "INTEGRATORS",
    "PAPER_FLOAT_ALTITUDE_M",
    "AtmosphereState",
    "BalloonConfig",
    "Diagnostics",
    "GustModel",
    "SimState",
    "Simulator",
    "StaticCableSolution",
    "SystemConfig",
    "TetherProfile",
    "WinchConfig",
    "WindProfile",
    "atmosphere",
    "available_sites",
    "balloon_static_force",
    "design_tapered_tether",
    "designed_tether",
]
