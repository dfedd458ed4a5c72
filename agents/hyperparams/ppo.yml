# PPO hyperparameters for tether_gym: an RL Baselines3 Zoo file (one block per environment id;
# `python -m rl_zoo3.train --algo ppo --env tether_gym/Deploy-v2 --gym-packages tether_gym
# --conf-file agents/hyperparams/ppo.yml`), also read by scripts/train.py (agents/training/).
# Keys besides the algorithm's own: n_envs, n_timesteps, policy, normalize, env_kwargs and
# env_wrapper (innermost first: the residual on a rule-based controller, then the dropped
# observation components; see agents/wrappers.py). The shipped policies
# agents/policies/ppo-deploy and ppo-retrieve were trained with these blocks (seed 0).
tether_gym/Deploy-v2:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  # A residual policy on the tension-limited controller (its action + the policy's, clipped),
  # as for retrieval: plain PPO (1.5 M steps from the paper's fast launch) matched the
  # controller at the 75th percentile but broke the cable in one 95-percentile episode in ten;
  # the residual keeps the controller's safety and learns to launch faster and load the cable
  # less. Train across the three Summer I winds with 10 % gusts; a 6,000 s limit (the default
  # is 20,000 s) cuts the idle tail of the 90/95-percentile episodes, and time_left is dropped
  # so the policy reads the same at the default limit.
  env_kwargs:
    wind_percentile: [75, 90, 95]
    gusts: true
    max_episode_s: 6000
  env_wrapper:
    - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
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

tether_gym/Retrieve-v2:
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  # A residual policy on the tension-limited controller (its action + the policy's, clipped):
  # plain PPO from a 2 m/s reel-in never found the venting that a 90-percentile retrieval needs
  # and learnt to stop above the jet and wait for the time limit (2.5M steps, two tries).
  # Training reward: the dynamic-pressure weight is cut from 1 to 0.1 (with the default, the
  # hours that a 90-percentile retrieval must spend with the balloon in the jet, q ~ 150-230 Pa,
  # cost more than the success bonus and progress together, so stopping above the jet pays
  # best), and the helium weight raised from 20 to 50 (per fraction of the fill vented) to ask
  # for less venting than the base controller's. Evaluation uses the default weights.
  env_kwargs:
    wind_percentile: [75, 90]
    gusts: true
    reward_weights: {dynamic_pressure: 0.1, helium: 50.0}
  env_wrapper:
    - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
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
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
