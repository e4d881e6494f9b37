"""Where a single learner's failures come from: how long each colliding mover had been in sight, how close
each static collision's goal was to an obstacle.

    python examples/failure_analysis.py --checkpoint checkpoints/single_agent.pt --density 3

Plays the evaluation protocol's episodes (``marine_pz.eval.run_episodes``, the seed of ``evaluate.py``) and,
for every ship collision, counts the steps from the colliding mover's last entry into the 120 m horizon to
the collision: a mover seen for only a few steps leaves little room to avoid it, one seen for dozens does.
"""

from __future__ import annotations

import argparse

import numpy as np

from marine_pz.eval import evaluation_world, run_episodes
from marine_pz.eval.protocol import SHIP, STATIC, PolicyController
from marine_pz.rl import load_policy
from marine_pz.rl.ppo import PRESETS, env_config_of


def sighting_steps(traj: np.ndarray, env: int, end: int, horizon: float) -> int:
    """The steps the mover nearest the agent at step ``end`` of environment ``env`` had been within ``horizon``
    of the agent without a break. ``traj``: (T, E, N, 4) states, agent first."""
    agent, movers = traj[end, env, 0, :2], traj[end, env, 1:, :2]
    mover = 1 + int(np.argmin(np.hypot(*(movers - agent).T)))
    seen = np.hypot(*(traj[: end + 1, env, mover, :2] - traj[: end + 1, env, 0, :2]).T) <= horizon
    start = end
    while start > 0 and seen[start - 1]:
        start -= 1
    return end - start


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", default="checkpoints/single_agent.pt")
    parser.add_argument("--density", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--min-steps", type=int, default=20, help="episodes shorter than this are excluded")
    args = parser.parse_args(argv)

    config = env_config_of(PRESETS["fast"], density=args.density)
    world = evaluation_world(config, args.episodes, args.seed)  # keeps its episodes' goals and obstacles
    records = run_episodes(config, PolicyController(load_policy(args.checkpoint)), world=world, record=True)
    goal_x, goal_y, static_x, static_y = world.goal_x[:, 0], world.goal_y[:, 0], world.static_x, world.static_y
    traj, outcome, steps = np.stack(records.trajectories), records.outcome, records.steps
    counted = steps >= args.min_steps

    ship = np.flatnonzero(outcome == SHIP)
    seen = np.array([sighting_steps(traj, e, steps[e], config.grid.horizon) for e in ship], dtype=int)
    print(f"ship collisions: {ship.size}, {int((~counted[ship]).sum())} in episodes under {args.min_steps} steps")
    print(f"  steps the mover had been in sight: {sorted(seen.tolist())}")
    print(f"  counted ones: {sorted(seen[counted[ship]].tolist())}")
    static = np.flatnonzero(outcome == STATIC)
    gap = np.array([np.hypot(static_x[e] - goal_x[e], static_y[e] - goal_y[e]).min() for e in static])
    print(f"static collisions: {static.size}, {int((~counted[static]).sum())} in episodes under {args.min_steps} steps")
    gaps = np.round(np.sort(gap[counted[static]])).astype(int).tolist()
    print(f"  counted ones, goal to nearest obstacle (m): {gaps}")


if __name__ == "__main__":
    main()
