"""A model-predictive planner: the cross-entropy method on the batched simulator itself.

Every decision the planner copies the environment's current state into P rows of its own
batched :class:`~tether_gym.tasks.runtime.TetherTask` (same task options, so the same physics,
wind and reward) and scores P candidate action sequences over the next H control steps by the
task's own reward (the one the benchmark ranks), with a cable break or ground contact
penalised a further ``break_penalty``, a planner-only margin cost above ``safe_ratio`` of the
strength, and credit ``terminal_weight x phi`` for the fraction phi of the task done at the
horizon's end (a launch to the station counts the cable paid out as well as the altitude).
Each rollout then flies ``tail`` more steps under the tension-limited controller, so that a
break that an over-fast pay-out only brings on ~1,000 s later (the jet at p95) still counts:
with the 200 s horizon alone two of ten p95 launches broke at ~1,100 s. Candidates are
per-step sequences whose noise is piecewise constant over blocks of ``block`` steps; each of
``iterations`` rounds refits the sampling mean and spread to the ``elites`` best and keeps the
best sequence seen, whose first action is taken. The next decision starts from that sequence
shifted by one step. The first round also scores the sequence the tension-limited controller
flies in the model (closed loop), the shifted previous plan and "hold the winch, valve
closed", so with an exact model the planner never scores below any of them.

Wind: the model flies the episode's own mean profile (the same Summer I percentile). Gusts
(``gusts``): ``"known"`` replays the gust sequence the environment will draw (a copy of the
episode's generator: a clairvoyant planner, an upper reference), ``"mean"`` treats them as
unknown and predicts their mean path (the current gust, which shows in the observed wind
speed, decaying as the Ornstein-Uhlenbeck process's expectation). The clairvoyant retrieval
plans without the margin cost and credits the task at the success bonus (``margin_penalty``,
``terminal_weight``): with the real gusts in its rollouts the way down through the jet cost
more within the window than the other planners' credit paid for it, and it put it off.
A drifting mean wind (``drift``, Station-v2) is scripted alike, one path for every row (the
drift does not depend on the actions): ``"known"`` replays the episode's drift (its draws
interleave with the gusts' in the episode's generator, both replayed in a step's order),
``"mean"`` flies its expectation from the present percentile and ``"forecast"`` the straight
lines through the observed forecast (``observe_forecast_h``). Like the gusts' present state,
the present percentile is the replica's own: the honest planners do not know the future only.

As an :class:`~agents.base.Agent` (``make_agent("mpc", task)``, ``scripts/evaluate.py --agent
mpc``) it sees only observations, so it keeps a replica of the episode: a one-system task with
the environment's options, reset with the episode's seed (``reset(seed)``), stepped with the
planner's own actions and checked against every observation (bit for bit; a mismatch raises).
The options it cannot see are given with ``env_options`` or, by default, identified: the wind
percentile from the reset observation (a 0.1 grid over [50, 99]), gusts and the time limit from
the first transition. Deterministic for a seed. :meth:`MPCPlanner.plan` plans from any
``TetherTask`` row directly (a live environment's ``env.unwrapped.task``).

The coupling to the environment's internals (the packed state arrays of ``TetherTask`` and its
simulator's gust update) is confined to :class:`_TaskAdapter`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from agents.base import ENV_IDS, Agent
from agents.controllers import make_controller
from tether_gym.tasks import kernel as task_kernel
from tether_gym.tasks.forecast import lead_name
from tether_gym.tasks.runtime import RowSnapshot, TetherTask

GUST_MODES = ("known", "mean")
DRIFT_MODES = ("known", "mean", "forecast")
PRIORS = ("tension-limited", "tension-limited-tuned", "tension-feedback")  # ``prior``'s names
TASKS = ("deploy", "retrieve", "station")  # the tasks the planner's credit phi is written for
HOLD_ACTION = np.array([0.0, -1.0])  # winch stopped, valve closed ("do nothing")


class _TaskAdapter:
    """Everything the planner needs from a :class:`TetherTask` beyond its public methods.

    The state of a row is the task's own snapshot (:meth:`TetherTask.snapshot`).
    """

    @staticmethod
    def goal(task: TetherTask, row: int) -> float:
        """Row ``row``'s goal altitude this episode, m (Station: the station altitude)."""
        return float(task._ep[row, task_kernel.E_GOAL])

    @staticmethod
    def options(task: TetherTask) -> dict[str, Any]:
        """The keyword arguments that rebuild ``task``'s configuration (shallow)."""
        cfg = task.config
        return {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}

    @staticmethod
    def script_gusts(model: TetherTask) -> None:
        """Make ``model``'s steps advance the gust state with the normal in
        ``model.scripted_normal`` (one draw shared by all rows) instead of its generators:
        the same exact Ornstein-Uhlenbeck update as the environment's."""
        gusts = model.sim.cfg.gusts
        if gusts is None:
            return

        class _Draw:
            def standard_normal(self, shape):
                return np.full(shape, model.scripted_normal)

        draw = _Draw()
        model.scripted_normal = 0.0
        model.sim.advance_gusts = lambda gust, dt, rngs: gusts.step(gust, dt, draw)

    @staticmethod
    def script_drift(model: TetherTask) -> None:
        """Make ``model``'s steps set the drifting percentile of every row to
        ``model.scripted_drift`` (one path shared by all rows: the drift does not depend on
        the actions) instead of drawing it."""
        if model.config.wind_drift is None:
            return
        model.scripted_drift = 0.0
        model._drift = lambda dt, rngs: model.set_drift(
            np.full(model.batch_size, model.scripted_drift)
        )

    @staticmethod
    def future_normals(
        task: TetherTask, rng: np.random.Generator | None, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """The next ``n`` normals the environment's generator will draw for its gusts and for
        its drifting wind (from a copy; the generator itself is untouched), in the order a step
        draws them (``GustModel.step``'s, then the drift's); zeros for what the task lacks."""
        gusts, drift = task.sim.cfg.gusts is not None, task.config.wind_drift is not None
        g, d = np.zeros(n), np.zeros(n)
        if rng is None or not (gusts or drift):
            return g, d
        clone = copy.deepcopy(rng)
        for t in range(n):
            if gusts:
                g[t] = clone.standard_normal((1,))[0]
            if drift:
                d[t] = clone.standard_normal()
        return g, d

    @staticmethod
    def drift_path(
        task: TetherTask, row: int, n: int, mode: str, normals: np.ndarray, forecast=None
    ) -> np.ndarray:
        """The drifting percentile (continuous) after each of the next ``n`` steps from row
        ``row``'s present one: ``"known"`` the drift's own update with the generator's
        ``normals`` (the path the episode flies, bit for bit), ``"mean"`` its expectation
        (normals 0: the percentile relaxing toward its mean), ``"forecast"`` the straight
        lines through the present percentile and ``forecast`` = ((lead steps...), (forecast
        percentiles...)), flat beyond the last lead. Empty without a drifting wind."""
        drift = task.config.wind_drift
        if drift is None:
            return np.zeros(0)
        p, p0 = task._drift_p[row : row + 1].copy(), task._drift_p0[row : row + 1]
        if mode == "forecast":
            steps, values = forecast
            lo, hi = drift.bounds
            path = np.interp(np.arange(1, n + 1), [0.0, *steps], [float(p[0]), *values])
            return np.clip(path, lo, hi)
        dt, path = task.config.control_interval_s, np.empty(n)
        z = normals if mode == "known" else np.zeros(n)
        for t in range(n):
            p = drift.step(p, p0, dt, z[t : t + 1])
            path[t] = p[0]
        return path

    @staticmethod
    def outcome(model: TetherTask) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(broken or grounded, fraction of the task done, the step's peak tension / strength)
        of every row after the last step: the fraction phi is what the task's success needs
        (deploy: 1 - |altitude - goal| / goal, and where the goal is the station the mean of
        that and the fraction of the cable paid out; retrieve: 1 - cable length / drum
        capacity; station: 1 within the band, falling to 0 a band's width outside it),
        clipped to [0, 1]."""
        info = model.info_arrays()
        failed = info["broken"] | info["ground_contact"]
        if model.config.task == "station":
            # In the band 1, falling linearly to 0 a band's width outside it.
            band = model.config.station_band_m
            off = np.abs(info["altitude_m"] - info["goal_altitude_m"]) - band
            phi = 1.0 - np.maximum(off, 0.0) / band
        elif model.config.task == "deploy":
            goal = info["goal_altitude_m"]
            phi = 1.0 - np.abs(info["altitude_m"] - goal) / goal
            # Where the goal is the station, success also needs the whole cable out: phi is
            # then the mean of the altitude's and the cable's fractions (else a balloon held at
            # the station altitude short of the full cable scores as done, and the planner
            # held it there; a difference, clipped at 0, would give no credit early on).
            station = model.station_goal
            cable = info["cable_length_m"] / model.full_length
            phi = np.where(station, 0.5 * (phi + cable), phi)
        else:
            phi = 1.0 - info["cable_length_m"] / model.full_length
        ratio = np.nan_to_num(info["tension_ratio_peak"], nan=1.0)
        return failed, np.clip(np.nan_to_num(phi), 0.0, 1.0), ratio


class MPCPlanner(Agent):
    """Cross-entropy-method MPC over the batched simulator (see the module docstring).

    Args:
        task: ``"deploy"``, ``"retrieve"`` or ``"station"``.
        horizon: H, control steps planned ahead (10 s each by default).
        block: steps per piecewise-constant block of the sampling noise.
        population: P, candidate sequences per round (the model's batch size).
        iterations: CEM rounds per decision.
        elites: candidates the sampling distribution is refitted to.
        init_std: the sampling spread of each action component at a decision's start.
        gusts: ``"known"`` (the environment's gust sequence) or ``"mean"`` (unknown gusts).
        drift: in a drifting mean wind (Station-v2), the path the model's percentile takes:
            ``"known"`` (the episode's own, from its generator), ``"mean"`` (the drift's
            expectation from the present percentile) or ``"forecast"`` (straight lines through
            the observed ``forecast_<lead>h``: needs ``observe_forecast_h``). None: ``gusts``'s
            mode (``"known"`` for the clairvoyant planner, ``"mean"`` for the honest one).
        break_penalty: added penalty (reward units) for a break or ground contact in a rollout.
        terminal_weight: value of the whole task beyond the horizon (reward units): a rollout
            still flying after its tail scores ``terminal_weight x phi``, phi the fraction of
            the task done at the horizon's end (see ``_TaskAdapter.outcome``); it stands in
            for the success bonus the horizon cannot see (deployment's goal needs 300 s on
            station) and outweighs the potential's per-step leak (1 - gamma) Phi, which on its
            own makes an undiscounted short-horizon planner back away from the goal. None: 50,
            except 100 (the success bonus) for the clairvoyant retrieval (``gusts="known"``).
            There the rollouts see the helium the tail's controller vents as the real gusts
            load the cable in the jet, ~1.8 reward units per km of cable reeled in at ~19 km of
            a p90 retrieval, more than the 50 / 32.7 km a plan is credited for it: reeling in
            scored below holding or paying out, which put the toll past the window's end (two
            of the ten small-suite p90 test retrievals paid cable back out and held 19-20 km
            after 1,000 steps; the evaluator stopped them unfinished after 3,100).
            Above the success bonus a plan is credited more for being on the way than for
            finishing within the window (with 120 the planner paid out at 1.5 km).
        tail: steps every rollout continues past the horizon under the tension-limited
            controller (a cheap look further ahead: a break there counts too).
        safe_ratio, margin_penalty: a planner-only cost of ``margin_penalty x excess^2`` per
            step, excess = (tension / strength - safe_ratio) / (1 - safe_ratio) clipped to
            [0, 1]: a margin against what lies beyond the horizon (the jet loads a full-length
            cable minutes after the pay-out that put it there), which the task's own tension
            penalty (weight 10 over a whole episode) is too small to buy. ``margin_penalty``
            None: 1, except 0 for the clairvoyant retrieval: the margin hedges against gusts
            the model does not know, and with them known the rollouts see the real tension
            and every break of the horizon and tail. The overload that a p90 retrieval's way
            down through the jet cannot avoid then only charged the plans that reached the jet
            within the window (~4.7 reward units where the credit for getting there was ~2.4),
            and holding or paying out scored better. (Launches keep it either way, as the
            committed Deploy ladder was planned.)
        replan_every: plan every this many steps, flying the plan in between.
        prior: the controller of the first step, of the rows' prior and of the tail:
            ``"tension-limited"`` or ``"tension-limited-tuned"``; default the tuned one for
            retrieval (with the untuned one, reeling in at up to 2 m/s, the retrieval planner
            stalled: 18.7 km of cable left after 2,400 steps of a p90 test retrieval that it
            finishes in 663 with the tuned one) and the untuned one for launches (the tuned
            launch is no better, and the committed Deploy ladder was planned with it).
        env_options: the environment's keyword arguments (``wind_percentile``, ``gusts``,
            ``max_episode_s``...); None identifies them from the observations.
        n_links, observe_wind_percentile, observe_goal, observe_forecast_h: the environment's
            observation layout.

    Launch plans vary the winch only (the valve stays closed); retrieval plans both.
    """

    name = "mpc"
    stateless = False

    def __init__(
        self,
        task: str = "deploy",
        horizon: int = 20,
        block: int = 5,
        population: int = 24,
        iterations: int = 2,
        elites: int = 6,
        init_std: float = 0.3,
        gusts: str = "known",
        drift: str | None = None,
        break_penalty: float = 1000.0,
        terminal_weight: float | None = None,
        tail: int = 80,
        safe_ratio: float = 0.8,
        margin_penalty: float | None = None,
        replan_every: int = 2,
        prior: str | None = None,
        env_options: dict[str, Any] | None = None,
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS} for the planner, got {task!r}")
        for name, v, lo in (
            ("horizon", horizon, 1),
            ("block", block, 1),
            ("population", population, 4),
            ("iterations", iterations, 1),
            ("elites", elites, 1),
            ("replan_every", replan_every, 1),
            ("tail", tail, 0),
        ):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if elites >= population:
            raise ValueError(f"elites must be < population ({population}), got {elites!r}")
        if replan_every > horizon:
            raise ValueError(f"replan_every must be <= horizon ({horizon}), got {replan_every!r}")
        if not (isinstance(init_std, (int, float)) and 0.0 < init_std <= 2.0):
            raise ValueError(f"init_std must be in (0, 2], got {init_std!r}")
        if gusts not in GUST_MODES:
            raise ValueError(f"gusts must be one of {GUST_MODES}, got {gusts!r}")
        if gusts == "mean":
            self.name = "mpc-mean"  # the registry's name of the non-clairvoyant planner
        drift = gusts if drift is None else drift
        if drift not in DRIFT_MODES:
            raise ValueError(f"drift must be one of {DRIFT_MODES} or None, got {drift!r}")
        if drift == "forecast":
            if not self.observe_forecast_h:
                raise ValueError(
                    "drift='forecast' plans on the observed forecast: pass observe_forecast_h "
                    "(the environment's leads, e.g. (1, 3, 6))"
                )
            if gusts == "mean":
                self.name = "mpc-forecast"
        clairvoyant_retrieval = task == "retrieve" and gusts == "known"
        if terminal_weight is None:
            terminal_weight = 100.0 if clairvoyant_retrieval else 50.0
        if margin_penalty is None:
            margin_penalty = 0.0 if clairvoyant_retrieval else 1.0
        if not (isinstance(break_penalty, (int, float)) and 0.0 <= break_penalty <= 1e9):
            raise ValueError(f"break_penalty must be in [0, 1e9], got {break_penalty!r}")
        if not (isinstance(terminal_weight, (int, float)) and 0.0 <= terminal_weight <= 1e6):
            raise ValueError(f"terminal_weight must be in [0, 1e6], got {terminal_weight!r}")
        if not (isinstance(safe_ratio, (int, float)) and 0.0 <= safe_ratio < 1.0):
            raise ValueError(f"safe_ratio must be in [0, 1), got {safe_ratio!r}")
        if not (isinstance(margin_penalty, (int, float)) and 0.0 <= margin_penalty <= 1e6):
            raise ValueError(f"margin_penalty must be in [0, 1e6], got {margin_penalty!r}")
        if env_options is not None and not isinstance(env_options, dict):
            raise TypeError(f"env_options must be a dict or None, got {env_options!r}")
        self.horizon, self.block, self.population = int(horizon), int(block), int(population)
        self.iterations, self.elites, self.init_std = int(iterations), int(elites), float(init_std)
        self.gusts, self.drift, self.break_penalty = gusts, drift, float(break_penalty)
        self.terminal_weight = float(terminal_weight)
        self.safe_ratio, self.margin_penalty = float(safe_ratio), float(margin_penalty)
        self.replan_every, self.tail = int(replan_every), int(tail)
        self.env_options = None if env_options is None else dict(env_options)
        if prior is None:
            prior = {"retrieve": "tension-limited-tuned", "station": "tension-feedback"}.get(
                task, "tension-limited"
            )
        if not isinstance(prior, str) or prior not in PRIORS:
            raise ValueError(f"prior must be one of {PRIORS}, got {prior!r}")
        self.prior = prior
        self._prior = make_controller(prior, task, **self.layout)
        # The observation's components that depend on the options only (not the forecast's).
        self._common = [i for i, n in enumerate(self.obs_names) if not n.startswith("forecast_")]
        self._dims = 2 if task == "retrieve" else 1  # launches and station keeping: winch only
        self._models: dict[tuple, TetherTask] = {}
        self.reset(None)

    # ------------------------------------------------------------------ episode replica
    def reset(self, seed: int | None = None) -> None:
        self._seed = seed
        self._rng = np.random.default_rng(None if seed is None else [int(seed), 0x4D5043])
        self._replica: TetherTask | None = None
        self._replica_rng: np.random.Generator | None = None
        self._options: dict[str, Any] | None = None
        self._history: list[np.ndarray] = []
        self._identify_pending = False
        self._plan: np.ndarray | None = None  # (H, 2) best sequence, its first step next
        self._plan_age = 0
        self._done = False
        self.decisions = 0

    def _new_replica(self, options: dict[str, Any]) -> tuple[TetherTask, np.random.Generator]:
        replica = TetherTask(1, task=self.task, **options)
        rng, _ = seeding.np_random(self._seed)
        replica.reset([0], [rng], None)
        for a in self._history:
            replica.step(a[None, :].astype(np.float64), [rng])
        return replica, rng

    def _identify_percentile(self, obs: np.ndarray) -> float:
        """The Summer I percentile (0.1 grid) whose reset observation is ``obs``: bisection on
        the downrange offset (which grows with the wind), then an exact check."""
        if self.observe_wind_percentile:
            guess = [round(50.0 + 49.0 * float(obs[self.idx("wind_percentile")]), 1)]
        else:
            probe = TetherTask(1, task=self.task, gusts=False, **self.layout)
            rng = np.random.default_rng(0)
            x = self.idx("downrange")

            def reset_obs(i: int) -> np.ndarray:
                probe.reset([0], [rng], {"wind_percentile": i / 10.0})
                return probe.observe()[0]

            lo, hi = 500, 990
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if reset_obs(mid)[x] <= obs[x]:
                    lo = mid
                else:
                    hi = mid
            # The forecast's components depend on the episode's generator (and its length),
            # not only on the percentile: the replica checks them once identified.
            common = self._common
            guess = [
                i / 10.0
                for i in (lo, hi, lo - 1, hi + 1)
                if np.array_equal(reset_obs(i)[common], obs[common])
            ]
        if not guess:
            raise ValueError(
                "mpc: the reset observation matches no Summer I percentile on a 0.1 grid; "
                "pass env_options={'wind_percentile': ...} (and gusts, max_episode_s)"
            )
        return guess[0]

    def _sync(self, obs: np.ndarray) -> None:
        """Build, identify or check the replica against the environment's observation."""
        obs = np.asarray(obs, dtype=np.float32)
        if self._replica is None:
            if self.env_options is not None:
                self._options = {**self.env_options, **self.layout}
            else:
                pct = self._identify_percentile(obs)
                self._options = {"wind_percentile": pct, "gusts": True, **self.layout}
                self._identify_pending = True
            self._replica, self._replica_rng = self._new_replica(self._options)
        elif self._identify_pending:
            self._identify_pending = False
            if not np.array_equal(self._replica.observe()[0], obs):
                self._identify_transition(obs)
        # Before the time limit is identified (first transition) the forecast's errors, drawn
        # after the path over the episode's length, cannot be checked yet.
        check = self._common if self._identify_pending else slice(None)
        if not np.array_equal(self._replica.observe()[0][check], obs[check]):
            raise ValueError(
                "mpc: the observation differs from the planner's replica of the episode (seed "
                f"{self._seed}, options {self._options}); pass env_options matching the "
                "environment and reset(seed) with the episode's seed"
            )

    def _identify_transition(self, obs: np.ndarray) -> None:
        """After the first step: try gusts off and the time limit read from ``time_left``."""
        dt = float(self._options.get("control_interval_s", 10.0))
        left = float(obs[self.idx("time_left")])
        limits: list[float | None] = [None]
        if left < 1.0:
            steps = round(len(self._history) * dt / (1.0 - left) / dt)
            limits += [dt * (steps + k) for k in (0, -1, 1, -2, 2) if steps + k >= 1]
        for gusts in (True, False):
            for limit in limits:
                opts = {**self._options, "gusts": gusts}
                opts.pop("max_episode_s", None)
                if limit is not None:
                    opts["max_episode_s"] = limit
                if opts == self._options:
                    continue
                replica, rng = self._new_replica(opts)
                if np.array_equal(replica.observe()[0], obs):
                    self._options, self._replica, self._replica_rng = opts, replica, rng
                    return

    # ------------------------------------------------------------------ acting
    def act(self, observation: np.ndarray) -> np.ndarray:
        obs = self._check_obs(observation)
        if self._done:  # the episode has ended: what follows is ignored by the evaluator
            return HOLD_ACTION.astype(np.float32)
        self._sync(obs)
        if self._history or not self._identify_pending:
            action = self.plan(self._replica, 0, self._replica_rng)
        else:  # options still being identified: the tension-limited action for step one
            action = self._prior.act(obs).astype(np.float64)
        action = np.clip(action, -1.0, 1.0).astype(np.float32)  # what the environment gets
        self._history.append(action.astype(np.float64))
        _, term, trunc = self._replica.step(self._history[-1][None, :], [self._replica_rng])
        self._done = bool(term[0] or trunc[0])
        return action

    # ------------------------------------------------------------------ planning
    def _model(self, source: TetherTask, percentile: float) -> TetherTask:
        """The planner's P-row task with ``source``'s options, reset in the same wind."""
        opts = _TaskAdapter.options(source)
        # In a drifting wind restore() moves the rows to the percentile of the snapshot: one
        # model serves the whole episode (reset in the first percentile, within the bounds).
        drifting = source.config.wind_drift is not None
        key = (repr(sorted(opts.items())), "drift" if drifting else percentile)
        if key not in self._models:
            opts.pop("task")
            model = TetherTask(self.population, task=self.task, **opts)
            rngs = [np.random.default_rng(0) for _ in range(self.population)]
            reset_opts = None if math.isnan(percentile) else {"wind_percentile": percentile}
            model.reset(np.arange(self.population), rngs, reset_opts)
            _TaskAdapter.script_gusts(model)
            _TaskAdapter.script_drift(model)
            self._models = {key: model}  # one wind at a time
        return self._models[key]

    def _rollout(
        self,
        model: TetherTask,
        snap: RowSnapshot,
        actions: np.ndarray,
        normals: np.ndarray,
        prior_row: int | None = None,
        drift: np.ndarray | None = None,
    ) -> np.ndarray:
        """Scores (P,) of action sequences (P, H, 2) from the snapshot; with ``prior_row``
        that row flies the tension-limited controller instead (its actions written back);
        ``drift`` is the drifting percentile's path over the rollout (a drifting wind)."""
        model.restore(snap)
        p, h = actions.shape[:2]
        score = np.zeros(p)
        alive = np.ones(p, dtype=bool)
        phi = phi_h = np.zeros(p)
        for t in range(h + self.tail):
            if t < h:
                step_actions = actions[:, t]
                if prior_row is not None:
                    obs = model.observe()[prior_row : prior_row + 1]
                    step_actions[prior_row] = self._prior.act_batch(obs)[0]
            else:  # the tail: every row continues under the tension-limited controller
                step_actions = self._prior.act_batch(model.observe()).astype(np.float64)
            model.scripted_normal = normals[t]
            if drift is not None and drift.size:
                model.scripted_drift = drift[t]
            reward, term, trunc = model.step(step_actions, [None] * p, copy=False)
            score[alive] += reward[alive]
            failed, phi, ratio = _TaskAdapter.outcome(model)
            score[alive & failed] -= self.break_penalty
            excess = np.clip((ratio - self.safe_ratio) / (1.0 - self.safe_ratio), 0.0, 1.0)
            score[alive] -= self.margin_penalty * excess[alive] ** 2
            alive &= ~(term | trunc)
            if t == h - 1:
                phi_h = phi.copy()
            if not alive.any():
                break
        # Beyond the horizon: credit for the fraction of the task done at the horizon's end,
        # where the candidates differ (rows still flying after the tail, which only looks for
        # breaks: by its end every row has flown ~800 s of the same controller, and credit read
        # there hardly tells a pay-out from a hold, so the planner dithered short of the goal).
        score[alive] += self.terminal_weight * phi_h[alive]
        return score

    def plan(
        self, source: TetherTask, row: int = 0, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """The action [winch, vent] (float64, in [-1, 1]) for ``source``'s row ``row`` now.

        ``rng`` is that row's generator (needed for ``gusts="known"``; untouched). Between
        replans (``replan_every``) the stored plan's next step is returned.
        """
        h, p = self.horizon, self.population
        if self._plan is not None and self._plan_age < self.replan_every:
            action = self._plan[self._plan_age].copy()
            self._plan_age += 1
            return action
        snap = source.snapshot(row)
        model = self._model(source, snap.percentile)
        n = h + self.tail
        known = "known" in (self.gusts, self.drift)  # else the future draws are not needed
        gust_z, drift_z = _TaskAdapter.future_normals(source, rng if known else None, n)
        normals = gust_z if self.gusts == "known" else np.zeros(n)
        forecast = None
        if self.drift == "forecast":
            obs = source.observe()[row]
            dt = source.config.control_interval_s
            forecast = (
                [lead * 3600.0 / dt for lead in self.observe_forecast_h],
                [
                    50.0 + 49.0 * float(obs[self.idx(lead_name(lead))])
                    for lead in self.observe_forecast_h
                ],
            )
        drift = _TaskAdapter.drift_path(source, row, n, self.drift, drift_z, forecast)
        if self.task == "station":  # the station rule's reference: the station altitude
            self._prior._z0 = _TaskAdapter.goal(source, row)
        if self._plan is None:
            mean = np.tile(HOLD_ACTION, (h, 1))
            shifted = None
        else:
            k = self._plan_age
            shifted = np.concatenate([self._plan[k:], np.repeat(self._plan[-1:], k, axis=0)])
            mean = shifted.copy()
        std = np.full((h, self._dims), self.init_std)
        n_blocks = -(-h // self.block)
        best_seq, best_score = None, -np.inf
        for it in range(self.iterations):
            noise = self._rng.standard_normal((p, n_blocks, self._dims))
            noise = np.repeat(noise, self.block, axis=1)[:, :h]
            cand = np.tile(mean, (p, 1, 1))
            cand[:, :, : self._dims] += std * noise
            if self._dims == 1:
                cand[:, :, 1] = -1.0
            if it == 0:
                cand[0] = HOLD_ACTION  # overwritten by the prior's closed-loop actions
                cand[1] = HOLD_ACTION
                if shifted is not None:
                    cand[2] = shifted
            else:
                cand[0] = best_seq
            np.clip(cand, -1.0, 1.0, out=cand)
            cand = cand.astype(np.float32).astype(np.float64)  # the actions the env will get
            score = self._rollout(
                model, snap, cand, normals, prior_row=0 if it == 0 else None, drift=drift
            )
            score = np.where(np.isnan(score), -np.inf, score)
            order = np.argsort(-score, kind="stable")
            if score[order[0]] > best_score:
                best_score, best_seq = float(score[order[0]]), cand[order[0]].copy()
            elite = cand[order[: self.elites], :, : self._dims]
            mean[:, : self._dims] = elite.mean(axis=0)
            std = np.maximum(elite.std(axis=0), 0.02)
        if best_seq is None:  # every rollout failed numerically: hold
            best_seq = np.tile(HOLD_ACTION, (h, 1))
        self._plan, self._plan_age = best_seq, 1
        self.decisions += 1
        self.last_score = best_score
        return best_seq[0].copy()


def make_mpc(task: str = "deploy", **kwargs: Any) -> MPCPlanner:
    """The registry's ``mpc`` agent for ``task`` (keyword arguments as MPCPlanner's)."""
    if task not in ENV_IDS:
        raise ValueError(f"task must be one of {tuple(ENV_IDS)}, got {task!r}")
    return MPCPlanner(task, **kwargs)
