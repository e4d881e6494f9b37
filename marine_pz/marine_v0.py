"""Versioned alias, PettingZoo style: ``from marine_pz import marine_v0; marine_v0.parallel_env()``."""

from marine_pz import env, parallel_env

__all__ = ["env", "parallel_env"]
