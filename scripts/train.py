"""Train PPO or SAC on tether_gym's deployment or retrieval task with a committed YAML config.

    python scripts/train.py --algo ppo --task deploy --progress    # into runs/ppo-deploy-seed0
    python scripts/train.py --algo ppo --task deploy --out runs/ppo-deploy-seed0 \
        --resume runs/ppo-deploy-seed0/checkpoints/model_250000_steps.zip
    python scripts/train.py --algo sac --task retrieve --timesteps 2e4 --n-envs 4 \
        --env-kwarg max_episode_s=3000

Hyperparameters: agents/hyperparams/{ppo,sac}.yml (RL Baselines3 Zoo layout, one block per
environment id). Writes model.zip, vecnormalize.pkl, agent.json and MODEL_CARD.md into --out
(default runs/ALGO-TASK-seedN; the folder's name is the policy's name in the tables; plus
checkpoints/, best/ and eval/), also when stopped with Ctrl-C (exit status 130). The
environments are seeded from the train split, best/ is chosen on the validation split
(--eval-episodes seeds per percentile); the final folder never holds a replay buffer (a SAC
checkpoint keeps its newest beside it, for --resume). See agents/training/ for the details.
"""

from agents.training import main

if __name__ == "__main__":
    raise SystemExit(main())
