"""Evaluate a checkpoint (or a baseline) with the paper's protocol (SPEC §7, paper Tables 3-4).

    python training/evaluate.py --checkpoint checkpoints/single_agent.pt --density 1 2 3 4 5
    python training/evaluate.py --policy goal_seeker --json

500 episodes per density from a fixed evaluation seed (disjoint from the training seeds), every episode in
its own environment and all of them stepped together; episodes shorter than 20 steps are excluded, as in the
paper, and the accuracy is also given without that exclusion. The COLREG compliance of the agents'
encounters (``marine_pz.eval.colregs_compliance``) is reported too. Prints a table; with ``--json``, one JSON
line last: a list with one object per density.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import EVAL_SEED

from marine_pz.core.config import EnvConfig
from marine_pz.eval import GoalSeeker, PolicyController, RandomController, run_episodes, summarize
from marine_pz.eval.colregs_compliance import judge_records, summarize_compliance

ROWS = [
    ("accuracy", "accuracy %"),
    ("accuracy_all", "accuracy, all episodes %"),
    ("mean_steps", "mean time step"),
    ("ship_collision", "ship collision %"),
    ("static_collision", "static collision %"),
    ("wall_collision", "wall collision %"),
    ("timeout", "zero collision (timeout) %"),
    ("excluded", "excluded (< 20 steps)"),
]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", help="a checkpoint of training/single_agent.py or shared_ppo.py")
    p.add_argument("--policy", choices=["checkpoint", "random", "goal_seeker"], default="checkpoint",
                   help="evaluate the checkpoint (default) or a baseline")  # fmt: skip
    p.add_argument("--density", type=int, nargs="+", default=[3], help="densities k (k static + k movers)")
    p.add_argument("--episodes", type=int, default=500, help="episodes per density")
    p.add_argument("--seed", type=int, default=EVAL_SEED, help="evaluation seed")
    p.add_argument("--min-steps", type=int, default=20, help="episodes shorter than this are excluded")
    p.add_argument("--no-colregs", action="store_true", help="evaluate with the COLREG encoding off")
    p.add_argument("--json", action="store_true", help="print one JSON line last")
    return p


def make_controller(args: argparse.Namespace):
    if args.policy == "random":
        return RandomController(args.seed)
    if args.policy == "goal_seeker":
        return GoalSeeker()
    if not args.checkpoint:
        raise SystemExit("--checkpoint PATH is required (or --policy random|goal_seeker)")
    from marine_pz.rl import load_policy

    return PolicyController(load_policy(args.checkpoint))


def evaluate_single(args: argparse.Namespace) -> list[dict]:
    controller = make_controller(args)
    results = []
    for k in args.density:
        if k < 0:
            raise SystemExit(f"--density must be non-negative, got {k}")
        config = EnvConfig.from_flat(n_movers=k, n_static=k, colregs=not args.no_colregs)
        start = time.perf_counter()
        records = run_episodes(config, controller, args.episodes, args.seed, record=True)
        row = {"density": k, **summarize(records.outcome, records.steps, args.min_steps)}
        row.update(summarize_compliance(judge_records(records, config)))
        row["seconds"] = round(time.perf_counter() - start, 3)
        results.append(row)
    return results


def _cell(value) -> str:
    text = "-" if value is None else f"{value:.2f}" if isinstance(value, float) else str(value)
    return f"{text:>14}"


def print_table(results: list[dict], title: str) -> None:
    """The paper's rows, one column per density, then the COLREG compliance."""
    print(title)
    header = f"{'density':<28}" + "".join(_cell(r["density"]) for r in results)
    print(header)
    print("-" * len(header))
    for key, label in [*ROWS, ("colreg_compliance", "COLREG compliance %")]:
        print(f"{label:<28}" + "".join(_cell(r[key]) for r in results))
    for name in ("head_on", "give_way", "overtaking", "stand_on"):
        cells = [f"{_cell(r['compliance_by_class'][name]).strip()} ({r['encounters'][name]})" for r in results]
        print(f"{'  ' + name + ' % (encounters)':<28}" + "".join(f"{c:>14}" for c in cells))
    print(f"{'seconds':<28}" + "".join(_cell(r["seconds"]) for r in results))


def main(argv: list[str] | None = None) -> list[dict]:
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise SystemExit(f"--episodes must be positive, got {args.episodes}")
    results = evaluate_single(args)
    name = args.checkpoint if args.policy == "checkpoint" else args.policy
    print_table(results, f"{name}: {args.episodes} episodes per density, seed {args.seed}")
    if args.json:
        print(json.dumps(results))
    return results


if __name__ == "__main__":
    main()
