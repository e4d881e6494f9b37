"""Evaluation: the paper's protocol (outcome rates) and baselines."""

from marine_pz.eval.protocol import (
    EpisodeRecords,
    GoalSeeker,
    PolicyController,
    RandomController,
    evaluation_world,
    run_episodes,
    summarize,
)

__all__ = [
    "EpisodeRecords",
    "GoalSeeker",
    "PolicyController",
    "RandomController",
    "evaluation_world",
    "run_episodes",
    "summarize",
]
