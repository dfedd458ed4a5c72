"""The integrators, one module each, sharing the result and carry rows of :mod:`.carry`.

``INTEGRATORS`` names them in the order of their code in the parameter vector (``P_INTEG``);
the step driver, :func:`tether_gym.physics.advance.advance_into`, calls the one a system's
parameters name. A new integrator is a module here whose step fills the result row
(:data:`.carry.N_RES`), its name appended below, and its branch in ``advance_into``.
"""

INTEGRATORS = ("rk4", "ros34pw2")
"""0: classic RK4 with the sub-step rule (:mod:`.rk4`); 1: ROS34PW2, the default
(:mod:`.ros34pw2`)."""
