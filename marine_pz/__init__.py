"""marine_pz: a PettingZoo multi-vessel environment with the collision grid of Teitgen et al. (2023)."""

from __future__ import annotations

from os import PathLike
from typing import Any

import gymnasium

from marine_pz.core.config import EnvConfig
from marine_pz.core.scenario import Scenario, load_scenario

__version__ = "0.1.0"
__all__ = ["SINGLE_SHIP_ID", "EnvConfig", "Scenario", "__version__", "env", "load_scenario", "parallel_env"]

SINGLE_SHIP_ID = "marine_pz/SingleShip-v0"
"""``gymnasium.make(SINGLE_SHIP_ID, **config_fields)``: the single learner (:class:`marine_pz.envs.SingleShipEnv`)."""

# Registered by id and entry point only: the env module is imported when an env is made. Importing marine_pz
# twice (or reloading it) must not register the id twice.
if SINGLE_SHIP_ID not in gymnasium.registry:
    gymnasium.register(id=SINGLE_SHIP_ID, entry_point="marine_pz.envs.gymnasium_env:SingleShipEnv")


def parallel_env(
    scenario: Scenario | dict | str | PathLike | None = None, render_mode: str | None = None, **config_fields: Any
):
    """The marine_pz world as a PettingZoo ``ParallelEnv``; see :class:`marine_pz.envs.MarineParallelEnv`."""
    from marine_pz.envs.parallel import MarineParallelEnv

    return MarineParallelEnv(scenario=scenario, render_mode=render_mode, **config_fields)


def env(scenario: Scenario | dict | str | PathLike | None = None, render_mode: str | None = None, **config_fields: Any):
    """The marine_pz world as a PettingZoo AEC env (``parallel_to_aec`` of :func:`parallel_env`)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(scenario=scenario, render_mode=render_mode, **config_fields))
