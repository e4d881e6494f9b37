"""The batched world (SPEC §2-4, §9): E environments × N ships as ``(E, N, ...)`` arrays — spawning and fair
starts, the step, observations and rewards, the traffic protocol and scenarios.

The world builds on perception (the grids it draws), the rules (the judge of its COLREG reward and its fair
starts) and the core; nothing here imports gymnasium, pettingzoo, torch or a plotting library.
"""

from marine_pz.world.outcomes import OUTCOME_NAMES, StepResult
from marine_pz.world.scenario import Scenario, load_scenario
from marine_pz.world.traffic import Traffic, load_traffic
from marine_pz.world.world import AUTO_RESET_MODES, World

__all__ = [
    "AUTO_RESET_MODES",
    "OUTCOME_NAMES",
    "Scenario",
    "StepResult",
    "Traffic",
    "World",
    "load_scenario",
    "load_traffic",
]
