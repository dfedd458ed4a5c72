# Residual PPO on the *tuned* tension-limited controller (agents/tuned_controllers.json) for
# Retrieve-v2, with v1's default reward weights. The residual on the default controller
# (ppo.yml's block) collapsed to holding the balloon at float on v1's rewards (0 % success over
# two 1M-step runs): that base breaks in 18 % of 90th-percentile retrievals and takes ~28,000 s,
# so early departures from it mostly break and cancelling its reel-in pays. The tuned base
# succeeds in 98 % at the 90th in ~9,200 s: the untrained residual starts there. The 20,000 s
# limit (twice the base's time) cuts idle tails; time_left is dropped so the policy reads the
# same at the default limit. For scripts/train.py (`--algo ppo --config
# agents/hyperparams/ppo-residual-tuned.yml`) and RL Zoo alike.
tether_gym/Retrieve-v2:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs:
    wind_percentile: [75, 90]
    gusts: true
    max_episode_s: 20000
  env_wrapper:
    - agents.wrappers.ResidualActionsWrapper: {base: tension-limited-tuned}
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
