# PPO for tether_gym/Station-v2 (issue 14 item 4: a learned station keeper). Plain PPO: the
# rule-based station keeper (agents.station.TensionFeedback) remembers the station altitude of
# its first observation, so it cannot sit under a residual policy (a residual base must be
# stateless). The untrained policy's mean action is "winch stopped, valve closed"
# (initial_action; PPO's default mean 0 would vent at half the valve's rate from the first
# step), which already keeps station most of the time at the 75th percentile; training learns
# when to pay out and reel in. Trained on the task's defaults (6 h episodes, the drifting
# Summer I wind with gust bursts) at the 75th and 90th percentiles. initial_action is a key only
# scripts/train.py reads, so this is not an RL Zoo file (`--algo ppo --config
# agents/hyperparams/ppo-station.yml --task station`).
tether_gym/Station-v2:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs:
    wind_percentile: [75, 90]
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
