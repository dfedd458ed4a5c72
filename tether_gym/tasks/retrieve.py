"""``tether_gym/Retrieve-v2``: bring the balloon on station back down to the winch.

The shortest built-in task, a template for a new one: options (:class:`RetrieveConfig`), one
parameter, the potential and the goal as compiled functions, the docstring and the
:class:`~tether_gym.tasks.TaskSpec`.
"""

from __future__ import annotations

from dataclasses import dataclass

from tether_gym.physics.kernels import njit
from tether_gym.physics.validate import check_range
from tether_gym.tasks import TaskSpec, col, register_task
from tether_gym.tasks import kernel as K
from tether_gym.tasks.base import TaskConfig

INITIAL_HELIUM_MIN = 0.86
"""Smallest ``initial_helium``. Retrieval starts with the full 32.7 km cable out: by bisection
the balloon holds it up in the 99-percentile Summer I wind from 0.793 of the nominal fill with
3 links, 0.821 with 5, 0.840 with 10 and 0.855 with 50 (less in weaker winds), so 0.86 works for
every n_links and percentile. A longer ``initial_cable_length_m`` may need more helium."""


@dataclass(frozen=True)
class RetrieveConfig(TaskConfig):
    """Retrieval's options: :class:`~tether_gym.envs.TaskConfig`'s and the goal's (SI)."""

    task: str = "retrieve"
    success_cable_length_m: float = 250.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("success_cable_length_m", self.success_cable_length_m, 10.0, 1e4, unit="m")


PARAMS = K.PARAMS.after(
    "retrieve parameters", "P_", col("success_l", "m", "cable length of success")
)
(P_SUCCESS_L,) = PARAMS.indices("success_l")


@njit(cache=True, borrows=True)
def potential(tp, d, y, k, e):
    """phi = 1 - L / drum capacity (paying out lowers it)."""
    return 1.0 - y[2 * k] / tp[K.T_FULL_L]


@njit(cache=True, borrows=True)
def judge(tp, d, y, k, e, row):
    """Success at the drum: the deployed cable shorter than ``success_cable_length_m``."""
    return y[2 * k] <= tp[P_SUCCESS_L], 0.0


DOC = """Bring a tethered balloon on station at 100,000 ft back down to the winch.

    ## Description
    The same system as ``Deploy-v2``, starting on station; the agent reels the cable in and
    may vent helium to lower the lift. Reeling in fast drags the balloon down through the
    wind and raises the tension (the paper had to winch an order of magnitude slower than at
    launch and valve 20 % of the helium). The task succeeds when the deployed cable is
    shorter than ``success_cable_length_m`` (default 250 m) without breaking it.

    ## Starting State
    Static equilibrium with the whole cable deployed (32.7 km, the balloon near 100,000 ft),
    the winch at rest, the nominal helium fill, in the episode's wind.

    ## Task options
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``success_cable_length_m`` | float | 250 | success when the cable is this short, m, in [10, 1e4] |
"""  # noqa: E501

SPEC = register_task(
    TaskSpec(
        name="retrieve",
        env_id="tether_gym/Retrieve-v2",
        config=RetrieveConfig,
        potential=potential,
        judge=judge,
        params=PARAMS,
        param_values=lambda task: (task.config.success_cable_length_m,),
        start_length=lambda config, full_length: full_length,
        default_episode_s=150_000.0,
        initial_helium_min=INITIAL_HELIUM_MIN,
        summary="reel the balloon on station back down to the winch",
        doc=DOC,
        entry_point="tether_gym.envs:RetrieveEnv",
        vector_entry_point="tether_gym.envs:RetrieveVectorEnv",
    ),
    replace=True,
)
