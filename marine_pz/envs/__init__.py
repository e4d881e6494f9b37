"""The environment layer: thin adapters over the batched core."""

from marine_pz.envs.gymnasium_env import SingleShipEnv
from marine_pz.envs.parallel import MarineParallelEnv

__all__ = ["MarineParallelEnv", "SingleShipEnv"]
