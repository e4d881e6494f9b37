"""sb3-contrib's MaskablePPO on the shielded single-ship env: the Rules' shield's masks (SPEC §11) in training.

    python examples/sb3_maskable_shield.py --total-steps 200000

``gymnasium.make("marine_pz/SingleShip-v0", shield="mask", ...)`` puts the shield's mask of the next action in
``info["action_mask"]`` and behind the env's ``action_masks()`` method, which is the convention
``sb3_contrib.MaskablePPO`` reads (through ``make_vec_env`` and its ``ActionMasker``-free detection): the learner
never samples an action the duties of its encounters forbid, and its log-probabilities and entropy are over the
admitted ones. The learned model is then played deterministically with the masks and judged with the project's
outcome rates, and the share of its actions that lay outside the masks is printed (0 with the masks applied).
Needs ``pip install "marine_pz[sb3]"`` (sb3-contrib is in that extra).
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
import torch
from outcome_rates import add_eval_arguments, add_run_arguments, add_single_ship_arguments, outcome_line
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.utils import get_action_masks
from stable_baselines3.common.env_util import make_vec_env

import marine_pz


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_run_arguments(p, 200_000, "environment steps")
    add_single_ship_arguments(p)
    add_eval_arguments(p, 100, "episodes")
    return p


def main() -> None:
    args = build_parser().parse_args()
    torch.set_num_threads(args.torch_threads)
    env_kwargs = {"frame_stack": 4, "n_static": args.density, "n_movers": args.density, "shield": "mask"}

    venv = make_vec_env(marine_pz.SINGLE_SHIP_ID, n_envs=args.n_envs, seed=args.seed, env_kwargs=env_kwargs)
    model = MaskablePPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.batch_size, ent_coef=0.01,
                        seed=args.seed)  # fmt: skip
    start = time.perf_counter()
    model.learn(total_timesteps=args.total_steps)
    print(f"trained MaskablePPO on {marine_pz.SINGLE_SHIP_ID} with shield='mask': {model.num_timesteps} steps in "
          f"{time.perf_counter() - start:.1f} s")  # fmt: skip

    env = gymnasium.make(marine_pz.SINGLE_SHIP_ID, **env_kwargs)
    outcomes, steps, outside, restricted, actions = [], [], 0, 0, 0
    obs, _ = env.reset(seed=args.eval_seed)
    while len(outcomes) < args.eval_episodes:
        masks = get_action_masks(env)
        action, _ = model.predict(obs, deterministic=True, action_masks=masks)
        actions += 1
        restricted += int(not np.all(masks))
        outside += int(not masks[int(action)])
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            outcomes.append(info["outcome"])
            steps.append(info["steps"])
            obs, _ = env.reset()
    print(f"masks: {restricted} of {actions} evaluation steps restricted by the shield, {outside} actions outside "
          "their mask")  # fmt: skip
    print(outcome_line(outcomes, steps, args.min_steps))


if __name__ == "__main__":
    main()
