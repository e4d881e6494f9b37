"""What the examples share: playing a learned policy on the ParallelEnv, and the paper's outcome rates."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from marine_pz.core.world import OUTCOME_NAMES
from marine_pz.eval import summarize


def play(env: Any, act: Callable[[dict[str, np.ndarray]], dict[str, int]], episodes: int, seed: int):
    """Play ``episodes`` episodes of a PettingZoo ParallelEnv (marine_pz's, possibly wrapped).

    Args:
        env: the env; its infos carry marine_pz's ``outcome`` and ``steps``.
        act: the live ships' observations to their actions.
        episodes: episodes to play, the first reset with ``seed`` and the next ones continuing its generator.
        seed: the evaluation seed.

    Returns:
        ``(outcomes, steps)``: the outcome name and the length of every ship's episode.
    """
    outcomes, steps = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        while env.agents:
            obs, _, terminations, truncations, infos = env.step(act({a: obs[a] for a in env.agents}))
            for agent, info in infos.items():
                if terminations[agent] or truncations[agent]:
                    outcomes.append(info["outcome"])
                    steps.append(info["steps"])
    return outcomes, steps


def outcome_line(outcomes: Sequence[str], steps: Sequence[int], min_steps: int = 20) -> str:
    """One line of the paper's outcome rates (``marine_pz.eval.summarize``, percentages 0-100).

    Episodes shorter than ``min_steps`` are left out of the rates, as in the paper; ``goal over every
    episode`` counts them.
    """
    codes = np.array([OUTCOME_NAMES.index(o) for o in outcomes], dtype=int)
    r = summarize(codes, np.asarray(steps, dtype=int), min_steps=min_steps)
    return (
        f"evaluation: {r['episodes']} ship-episodes ({r['excluded']} shorter than {min_steps} steps excluded): "
        f"goal {r['accuracy']:.1f} %, ship {r['ship_collision']:.1f} %, static {r['static_collision']:.1f} %, "
        f"wall {r['wall_collision']:.1f} %, timeout {r['timeout']:.1f} %; goal over every episode "
        f"{r['accuracy_all']:.1f} %, mean length {r['mean_steps_all']:.1f} steps"
    )
