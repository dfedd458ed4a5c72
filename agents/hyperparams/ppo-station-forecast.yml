# PPO for tether_gym/Station-v2 with the goal and a forecast observed: ppo-station-goal.yml with
# observe_forecast_h [1, 3, 6] (the percentile the drifting mean wind will have 1, 3 and 6 h on,
# with the sourced error of tether_gym.envs.ForecastError), to measure what the forecast is worth
# to a learned keeper (the same network, steps and seeds as ppo-station-goal.yml). Train with
# `--algo ppo --config agents/hyperparams/ppo-station-forecast.yml --task station`; the evaluator
# plays a suite with the options a policy needs (they do not change the episodes).
tether_gym/Station-v2:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs:
    wind_percentile: [75, 90]
    observe_goal: true
    observe_forecast_h: [1, 3, 6]
  env_wrapper:
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  initial_action: [0.0, -1.0]
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
