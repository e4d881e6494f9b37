"""The core, numpy and numba kernels: config, dynamics, collision grid, COLREGs, scenarios and the batched world.

Nothing here imports gymnasium, pettingzoo, torch or a plotting library.
"""

from marine_pz.core.config import (
    ColregConfig,
    DynamicsConfig,
    EnvConfig,
    EpisodeConfig,
    GridConfig,
    WorldConfig,
)
from marine_pz.core.scenario import Scenario, load_scenario
from marine_pz.core.world import OUTCOME_NAMES, StepResult, World

__all__ = [
    "OUTCOME_NAMES",
    "ColregConfig",
    "DynamicsConfig",
    "EnvConfig",
    "EpisodeConfig",
    "GridConfig",
    "Scenario",
    "StepResult",
    "World",
    "WorldConfig",
    "load_scenario",
]
