# SAC hyperparameters for tether_gym: an RL Baselines3 Zoo file (one block per environment id;
# keys as in ppo.yml), also read by scripts/train.py.
# Smoke-tested only: no SAC policy is shipped, and these settings have not been tuned.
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
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.995
  tau: 0.005
  learning_rate: !!float 3e-4
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[128, 128])"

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
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.995
  tau: 0.005
  learning_rate: !!float 3e-4
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[128, 128])"
