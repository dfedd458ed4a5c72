# Plain PPO for tether_gym (issue 14 item 2: the baseline without a controller underneath): the
# Deploy-v2 block of ppo.yml without the residual wrapper, so the policy's action is the winch
# and valve command itself. Same budget (1M steps), winds, gusts, episode limit, network and
# optimiser settings as the residual policy, so the two compare like for like. An RL Baselines3
# Zoo file (`python -m rl_zoo3.train --algo ppo --env tether_gym/Deploy-v2 --gym-packages
# tether_gym --conf-file agents/hyperparams/ppo-plain.yml`), also read by scripts/train.py
# (`--algo ppo --config agents/hyperparams/ppo-plain.yml`). No retrieval block: plain PPO never
# found the venting a 90-percentile retrieval needs (ppo.yml's note).
tether_gym/Deploy-v2:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs:
    wind_percentile: [75, 90, 95]
    gusts: true
    max_episode_s: 6000
  env_wrapper:
    - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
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
