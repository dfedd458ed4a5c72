"""The state a step reads and writes (:class:`SimState`) and what it reports
(:class:`Diagnostics`): frozen dataclasses of per-system arrays, SI units."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


class _BatchOps:
    """Sub-batch selection and merging for frozen dataclasses of per-system arrays."""

    def select(self, index):
        """The sub-batch at ``index`` (an integer array or a boolean mask)."""
        out = {}
        for f in dataclasses.fields(self):
            arr = getattr(self, f.name)
            out[f.name] = None if arr is None else arr[index]
        return type(self)(**out)

    def merge(self, index, other):
        """A copy with the systems at ``index`` replaced by ``other``'s."""
        out = {}
        for f in dataclasses.fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            if mine is None or theirs is None:  # optional memory (SimState.solver): dropped
                out[f.name] = None
                continue
            arr = mine.copy()
            arr[index] = theirs
            out[f.name] = arr
        return type(self)(**out)


@dataclass(frozen=True)
class SimState(_BatchOps):
    """State of B systems (arrays with a leading batch dimension; SI units).

    Attributes:
        psi: segment angles from the horizontal, rad (B, K): the N links (winch first), then
            the harness (theta + pi/2) when the pitch degree of freedom is on.
        psi_dot: their rates, rad/s.
        cable_length: deployed length L, m.
        winch_rate: applied winch rate dL/dt, m/s (positive pays out).
        helium_mass: helium in the balloon, kg.
        time: simulated time, s.
        gust: gust process state xi (unit variance; 0 without gusts).
        wind_index: each system's row in the simulator's wind bank.
        helium_vented_valve: helium let out through the valve so far, kg.
        helium_vented_ducts: helium lost through the ducts at full volume so far, kg.
        diverged: the integration failed for this system; its state is frozen.
        solver: the integrator's memory between steps (B, Simulator.carry_size()): the last
            evaluation and the Jacobian (see ``carry.C_*``), or None for none. It never
            changes the physics beyond the integrator's accuracy; it makes a step a pure
            function of the state, so the same states give the same results bit for bit. A
            memory of another shape or with non-finite entries is ignored.
    """

    psi: np.ndarray
    psi_dot: np.ndarray
    cable_length: np.ndarray
    winch_rate: np.ndarray
    helium_mass: np.ndarray
    time: np.ndarray
    gust: np.ndarray
    wind_index: np.ndarray
    helium_vented_valve: np.ndarray
    helium_vented_ducts: np.ndarray
    diverged: np.ndarray
    solver: np.ndarray | None = None

    @property
    def batch_size(self) -> int:
        """Number of systems B."""
        return self.psi.shape[0]


@dataclass(frozen=True)
class Diagnostics(_BatchOps):
    """What an operator or an analyst would read after each step (arrays over the batch, SI).

    Hinge arrays have N+1 entries: index 0 is the winch, index N the top of the cable (the
    balloon end). Tensions come from Eq. (16) of the paper; the top one from the balloon's force
    balance.
    """

    time: np.ndarray  # s
    balloon_position: np.ndarray  # (B, 2) x downrange, z altitude of the balloon's centre, m
    balloon_velocity: np.ndarray  # (B, 2) m/s
    cable_length: np.ndarray  # m
    winch_rate: np.ndarray  # applied, m/s
    vent_rate: np.ndarray  # applied, kg/s
    winch_acceleration: np.ndarray  # applied over the last sub-step, m/s^2
    link_angles: np.ndarray  # (B, N) rad from horizontal
    link_rates: np.ndarray  # (B, N) rad/s
    pitch: np.ndarray  # balloon pitch theta, rad (0 when held)
    hinge_positions: np.ndarray  # (B, N+1, 2) m
    hinge_forces: np.ndarray  # (B, N+1, 2) force on each hinge from the cable below it, N
    tensions: np.ndarray  # (B, N+1) N
    strengths: np.ndarray  # (B, N+1) N
    tension_ratio_max: np.ndarray  # largest tension/strength at the hinges now
    tension_ratio_peak: np.ndarray  # largest tension/strength over the step's sub-steps
    balloon_force_on_cable: np.ndarray  # (B, 2) N (horizontal, vertical)
    dynamic_pressure: np.ndarray  # Pa (Eq. 15)
    helium_mass: np.ndarray  # kg
    gas_volume: np.ndarray  # m^3
    gross_lift: np.ndarray  # buoyancy rho g V, N
    net_lift: np.ndarray  # buoyancy - weight of balloon, payload and helium, N
    cable_mass_deployed: np.ndarray  # kg
    wind_speed: np.ndarray  # at the balloon, m/s
    kinetic_energy: np.ndarray  # J
    potential_energy: np.ndarray  # gravity + buoyancy potential, J
    helium_vented_valve: np.ndarray  # kg so far
    helium_vented_ducts: np.ndarray  # kg so far
    substeps: np.ndarray  # integrator steps (RK4 sub-steps) used in the last step
    evaluations: np.ndarray  # evaluations of the equations of motion in the last step
    slack: np.ndarray  # out of lift (ground contact or a hinge in compression): the model ends
    broken: np.ndarray  # tension >= strength at a hinge in the step, before any out of lift
    cable_grounded: np.ndarray  # the cable lay on the ground at the winch (not out of lift)
    diverged: np.ndarray  # the integration failed; the state is frozen

    @property
    def altitude(self) -> np.ndarray:
        """Altitude of the balloon's centre, m."""
        return self.balloon_position[:, 1]

    @property
    def downrange(self) -> np.ndarray:
        """Downrange distance of the balloon's centre from the winch, m."""
        return self.balloon_position[:, 0]

    @property
    def tension_winch(self) -> np.ndarray:
        """Cable tension at the winch, N."""
        return self.tensions[:, 0]

    @property
    def tension_balloon(self) -> np.ndarray:
        """Cable tension at the balloon end, N."""
        return self.tensions[:, -1]

    @property
    def mechanical_energy(self) -> np.ndarray:
        """Kinetic + gravitational + buoyancy potential energy, J."""
        return self.kinetic_energy + self.potential_energy
