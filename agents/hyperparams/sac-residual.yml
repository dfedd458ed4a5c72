# Residual SAC for tether_gym (issue 14 item 2): sac.yml's Deploy-v2 block with the policy's
# action added to the tension-limited controller's (as ppo.yml's residual PPO), and the entropy
# coefficient starting at 0.01 (SB3's "auto_<initial>"; its default 1.0 makes the first
# residuals large, and a large residual on the launch breaks the cable). Plain SAC (sac.yml,
# 100k steps) vented 13 % of the helium during launch and reached 0 % success at p75. 300k
# steps, 8 envs, one gradient step per vector step. For scripts/train.py (`--algo sac --config
# agents/hyperparams/sac-residual.yml`) and RL Zoo alike.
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
  policy_kwargs: "dict(net_arch=[128, 128])"
