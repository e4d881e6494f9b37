"""The core: the numbers and kernels every layer uses — the config, the ships' dynamics, the numba plumbing and the
gym-free constants.

Nothing here imports another layer of marine_pz, nor gymnasium, pettingzoo, torch or a plotting library.
"""

from marine_pz.core.config import (
    ColregConfig,
    DynamicsConfig,
    EnvConfig,
    EpisodeConfig,
    GridConfig,
    JudgeConfig,
    WorldConfig,
)
from marine_pz.core.constants import SINGLE_SHIP_ID

__all__ = [
    "SINGLE_SHIP_ID",
    "ColregConfig",
    "DynamicsConfig",
    "EnvConfig",
    "EpisodeConfig",
    "GridConfig",
    "JudgeConfig",
    "WorldConfig",
]
