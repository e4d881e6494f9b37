"""Stable-Baselines3 PPO on the Gymnasium env ``marine_pz/SingleShip-v0``, then its evaluation.

    python examples/sb3_single_ship.py --total-steps 200000

Demonstrates that marine_pz is an ordinary Gymnasium env: ``gymnasium.make("marine_pz/SingleShip-v0",
frame_stack=4, ...)`` (the paper's 832-value input, any config field as a keyword) goes straight into SB3's
``make_vec_env`` and ``PPO("MlpPolicy", ...)``. The learned model is then played deterministically and
judged with the project's own outcome rates (``marine_pz.eval.summarize``: goal, ship, static, wall,
timeout). Needs ``pip install "marine_pz[sb3]"``.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import torch
from outcome_rates import add_eval_arguments, add_run_arguments, add_single_ship_arguments, outcome_line
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import marine_pz


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_run_arguments(p, 200_000, "environment steps")
    add_single_ship_arguments(p)
    p.add_argument("--save", help="save the trained model to this path (.zip)")
    add_eval_arguments(p, 100, "episodes")
    return p


def main() -> None:
    args = build_parser().parse_args()
    torch.set_num_threads(args.torch_threads)
    env_kwargs = {"frame_stack": 4, "n_static": args.density, "n_movers": args.density}

    venv = make_vec_env(marine_pz.SINGLE_SHIP_ID, n_envs=args.n_envs, seed=args.seed, env_kwargs=env_kwargs)
    model = PPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.batch_size, ent_coef=0.01, seed=args.seed)
    start = time.perf_counter()
    model.learn(total_timesteps=args.total_steps)
    print(f"trained SB3 PPO on {marine_pz.SINGLE_SHIP_ID}: {model.num_timesteps} steps in "
          f"{time.perf_counter() - start:.1f} s")  # fmt: skip
    if args.save:
        model.save(args.save)
        print(f"saved the model to {args.save}")

    env = gymnasium.make(marine_pz.SINGLE_SHIP_ID, **env_kwargs)
    outcomes, steps = [], []
    obs, _ = env.reset(seed=args.eval_seed)
    while len(outcomes) < args.eval_episodes:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            outcomes.append(info["outcome"])
            steps.append(info["steps"])
            obs, _ = env.reset()
    print(outcome_line(outcomes, steps, args.min_steps))


if __name__ == "__main__":
    main()
