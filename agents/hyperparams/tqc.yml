# TQC (Truncated Quantile Critics, sb3-contrib) for tether_gym (issue 14 item 2): an RL Baselines3
# Zoo file, also read by scripts/train.py (`--algo tqc`). The same settings as
# sac-residual.yml (a residual on the tension-limited controller, the entropy coefficient
# starting at 0.01, 300k steps, 8 envs, one gradient step per vector step) with TQC's
# distributional critics: 2 critics of 25 quantiles, the top 2 per critic dropped from the
# target (sb3-contrib's defaults), to curb the over-estimation that a rare break hides behind.
tether_gym/Deploy-v2:
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    wind_percentile: [75, 90, 95]
    gusts: true
    max_episode_s: 6000
  env_wrapper:
    - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.995
  tau: 0.005
  learning_rate: !!float 3e-4
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[128, 128], n_quantiles=25, n_critics=2)"

tether_gym/Retrieve-v2:
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    wind_percentile: [75, 90]
    gusts: true
    control_interval_s: 30
  env_wrapper:
    - agents.wrappers.ResidualActionsWrapper: {base: tension-limited-tuned}
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.995
  tau: 0.005
  learning_rate: !!float 3e-4
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[128, 128], n_quantiles=25, n_critics=2)"
