"""marine_pz: a PettingZoo multi-vessel environment with the collision grid of Teitgen et al. (2023)."""

from __future__ import annotations

from os import PathLike
from typing import Any

from marine_pz.core.config import EnvConfig
from marine_pz.core.scenario import Scenario, load_scenario

__version__ = "0.1.0"
__all__ = ["EnvConfig", "Scenario", "__version__", "env", "load_scenario", "parallel_env"]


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
