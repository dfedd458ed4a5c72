# PPO-Lagrangian for tether_gym (issue 14 item 2): the blocks of ppo.yml (the residual policy on
# the tension-limited controller) plus a Lagrange multiplier on info["cost"] (1 in a control
# step whose tension/strength ratio reaches 0.8), see agents/constrained.py: the policy trains
# on r - lambda c, lambda <- clip(lambda + lr (mean episode cost - cost_limit), 0, max) once per
# rollout. cost_limit 1 = 10 s above 0.8 per episode (with 10, five 1M-step launches never
# raised lambda from 0: their mean episode cost was 2-6, so the constraint never bound and
# the result was the residual policy's). For scripts/train.py only
# (`--algo ppo --config agents/hyperparams/ppo-lagrangian.yml`): RL Zoo does not know the
# `lagrangian` key.
tether_gym/Deploy-v2:
  n_envs: 16
  n_timesteps: 1000000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
  env_kwargs:
    wind_percentile:
    - 75
    - 90
    - 95
    gusts: true
    max_episode_s: 6000
  env_wrapper:
  - agents.wrappers.ResidualActionsWrapper:
      base: tension-limited
  - agents.wrappers.DropObservationsWrapper:
      drop:
      - time_left
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))
  lagrangian:
    cost_limit: 1.0
    lr: 0.05
    initial: 0.0
    max_multiplier: 5.0
tether_gym/Retrieve-v2:
  n_envs: 16
  n_timesteps: 2000000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
  env_kwargs:
    wind_percentile:
    - 75
    - 90
    gusts: true
    reward_weights:
      dynamic_pressure: 0.1
      helium: 50.0
  env_wrapper:
  - agents.wrappers.ResidualActionsWrapper:
      base: tension-limited
  - agents.wrappers.DropObservationsWrapper:
      drop:
      - time_left
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))
  lagrangian:
    cost_limit: 1.0
    lr: 0.05
    initial: 0.0
    max_multiplier: 5.0
