"""Learning (torch): one PPO over the rows of the batched core, checkpoints and trained policies."""

from marine_pz.rl.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from marine_pz.rl.frame_stack import FrameStack
from marine_pz.rl.policy import Policy, load_policy
from marine_pz.rl.ppo import PPO, PRESETS, PPOConfig

__all__ = [
    "PPO",
    "PRESETS",
    "CheckpointError",
    "FrameStack",
    "PPOConfig",
    "Policy",
    "load_checkpoint",
    "load_policy",
    "save_checkpoint",
]
