"""The paper's observation (SPEC §5-6): the collision grid, the COLREG encoding of its classes, the ego-frame
transform and the frame stack; and the grid's rules reading, which draws the judge's roles
(:mod:`marine_pz.rules`) as grid classes.

Perception builds on the rules and the core; nothing here imports gymnasium, pettingzoo, torch or a plotting
library.
"""

from marine_pz.perception.colregs import CLASS_NAMES, classify, classify_batch
from marine_pz.perception.frame_stack import FrameStack
from marine_pz.perception.grid import GridLayout, build_grids, cell_centers

__all__ = ["CLASS_NAMES", "FrameStack", "GridLayout", "build_grids", "cell_centers", "classify", "classify_batch"]
