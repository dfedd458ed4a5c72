"""Train PPO, SAC or TQC on ``Deploy-v2`` / ``Retrieve-v2`` (the engine of ``scripts/train.py``).

Hyperparameters come from YAML files in RL Baselines3 Zoo's layout (``agents/hyperparams/
ppo.yml``, ``sac.yml``): one block per environment id with ``n_envs``, ``n_timesteps``,
``policy``, ``normalize`` (bool or VecNormalize's keyword arguments), ``env_kwargs``,
``policy_kwargs`` (a dict or the Zoo's ``"dict(...)"`` string) and the algorithm's own keyword
arguments (``learning_rate`` may be the Zoo's ``lin_3e-4``), and the Zoo's ``env_wrapper``
with the two wrappers of :mod:`agents.wrappers`, innermost first::

    env_wrapper:
      - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
      - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}

(residual policy learning on a rule-based controller, ``base_kwargs`` for its constructor; the
observation components the policy does not see, by name). The committed files hold only keys
that RL Baselines3 Zoo knows, so ``python -m rl_zoo3.train --conf-file agents/hyperparams/
ppo.yml`` trains the same configurations (on one Gymnasium environment per worker, with the
Gymnasium wrappers); here the entries become the batched simulator's VecEnv wrappers
(``ResidualActions``, ``DropObservations``), which act identically.

Keys that only this module reads (a file with them is not a valid Zoo file): ``eval_env_kwargs``
(merged over ``env_kwargs`` for the periodic evaluation), ``initial_action`` (the untrained
policy's mean action, set through the output layer's bias, so exploration starts near a
sensible winch rate instead of a standing winch and a half-open valve), and the older spellings
of the wrappers, ``drop_observations`` (a list of names) and ``residual_agent`` (a rule-based
agent, by name or as ``{name: ..., kwargs: {...}}``).

Training runs on the batched simulator (``make_sb3_vec_env``) wrapped in VecMonitor and, with
``normalize``, VecNormalize, its sub-environments seeded from the train split of
:mod:`agents.evaluation` (training seed s: ``s * 10,000 + i``). Every ``eval_freq`` steps the
policy (with frozen copies of the normalisation statistics) plays the validation split's first
``eval_episodes`` seeds at every validation percentile (the training winds' percentiles; the
same paired episodes every time), and the best mean return so far is kept in ``OUT/best``
(model.zip, vecnormalize.pkl, agent.json: evaluable as it is). Checkpoints (model +
VecNormalize statistics, and for SAC the replay buffer, only the newest one kept, in its own
``model_replay_buffer_<N>_steps.pkl``) go to ``OUT/checkpoints`` with the wall time so far in
``model_train_state_<N>_steps.json``; per-episode info terms go to the SB3 logger under
``episode/``. ``OUT`` receives ``model.zip``, ``vecnormalize.pkl``, ``agent.json`` (written at the
start, completed at the end) and ``MODEL_CARD.md``, also when training is interrupted
(KeyboardInterrupt / SIGINT: the model as it stands is saved, marked ``interrupted``); never a
replay buffer. After ``--resume`` the wall times are those of all segments together. PPO trains
whole rollouts (``n_steps * n_envs``), so it may pass the requested step count by up to one
rollout; the progress bar's total is the count it will reach.

The modules, each importing only those above it: :mod:`~agents.training.config` (hyperparameter
blocks), :mod:`~agents.training.envs` (the VecEnv chain), :mod:`~agents.training.callbacks`,
:mod:`~agents.training.resume` (checkpoints, wall times), :mod:`~agents.training.card`
(MODEL_CARD.md), :mod:`~agents.training.loop` (:func:`train`) and :mod:`~agents.training.cli`
(``scripts/train.py``). Their public names are re-exported here.
"""

from agents.training.card import write_model_card
from agents.training.cli import main
from agents.training.config import (
    HYPERPARAMS_DIR,
    OWN_KEYS,
    agent_params,
    algo_kwargs,
    block_wrappers,
    load_hyperparams,
    normalize_kwargs,
    residual_spec,
    wrapper_entries,
)
from agents.training.envs import make_env, set_initial_action
from agents.training.loop import train
from agents.training.resume import checkpoint_files, planned_steps, training_state

__all__ = [
    "HYPERPARAMS_DIR",
    "OWN_KEYS",
    "agent_params",
    "algo_kwargs",
    "block_wrappers",
    "checkpoint_files",
    "load_hyperparams",
    "main",
    "make_env",
    "normalize_kwargs",
    "planned_steps",
    "residual_spec",
    "set_initial_action",
    "train",
    "training_state",
    "wrapper_entries",
    "write_model_card",
]
