"""tether_gym: a high-altitude tethered-balloon simulator and winch-control RL benchmark.

Importing the package registers the Gymnasium environments ``tether_gym/Deploy-v1`` and
``tether_gym/Retrieve-v1`` (the environment modules themselves load only when one is made).
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_IDS = ("tether_gym/Deploy-v1", "tether_gym/Retrieve-v1")

for _env_id, _name in zip(ENV_IDS, ("Deploy", "Retrieve"), strict=True):
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point=f"tether_gym.envs:{_name}Env",
            vector_entry_point=f"tether_gym.envs:{_name}VectorEnv",
        )
