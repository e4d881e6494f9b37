"""Evaluate a checkpoint (or a baseline) with the paper's protocol (SPEC §7, paper Tables 3-4).

    python training/evaluate.py --checkpoint checkpoints/single_agent.pt --density 1 2 3 4 5
    python training/evaluate.py --policy goal_seeker --json
    python training/evaluate.py --checkpoint checkpoints/single_agent.pt --mover-policy checkpoints/shared_policy.pt
    python training/evaluate.py --mode shared --checkpoint checkpoints/shared_policy.pt --n-agents 8

``--mode single`` (default): the paper's single learner among k random movers (or ``--mover-policy`` traffic)
and k static obstacles, 500 episodes per density. ``--mode shared``: the world of ``shared_ppo.py``, every
agent steered by the checkpoint (default 4 agents, 3 static obstacles, no movers), 500 episodes, every
agent-episode counted. Each episode plays in its own environment, all of them stepped together, from a fixed
evaluation seed disjoint from the training seeds; episodes shorter than 20 steps are excluded, as in the
paper, and every figure is also given without that exclusion (``accuracy_all``, ``ship_collision_all``, ...).
The COLREG compliance of the agents' encounters (``marine_pz.eval.colregs_compliance``) is reported in both
modes. Prints a table; with ``--json``, one JSON line last: a list with one object per density (single), one
object (shared).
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
    ("mean_steps", "mean time step"),
    ("ship_collision", "ship collision %"),
    ("static_collision", "static collision %"),
    ("wall_collision", "wall collision %"),
    ("timeout", "zero collision (timeout) %"),
    ("excluded", "excluded (< 20 steps)"),
]


def over_all_episodes(rows: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The rows of the same figures over every episode, the short ones included (their ``_all`` keys; SPEC §7
    asks for the figures with and without the exclusion)."""
    return [(f"{key}_all", "  " + label) for key, label in rows]


ALL_ROWS = over_all_episodes(ROWS[:-1])
SHARED_KEYS = ("accuracy", "ship_ship_collision", "static_collision", "wall_collision", "timeout", "mean_steps",
               "colreg_compliance", "compliance_by_class", "encounters")  # fmt: skip
"""The keys of the ``--mode shared --json`` object (more follow them: the world, counts, the seconds)."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--mode",
        choices=["single", "shared"],
        default="single",
        help="single: the paper's learner among movers, per density; shared: every agent a learner",
    )
    p.add_argument("--checkpoint", help="a checkpoint of training/single_agent.py or shared_ppo.py")
    p.add_argument(
        "--policy",
        choices=["checkpoint", "random", "goal_seeker"],
        default="checkpoint",
        help="evaluate the checkpoint (default) or a baseline",
    )
    p.add_argument("--density", type=int, nargs="+", default=[3], help="single mode: densities k (k static + k movers)")
    p.add_argument("--n-agents", type=int, default=4, help="shared mode: agents per environment")
    p.add_argument("--n-static", type=int, default=3, help="shared mode: static obstacles per environment")
    p.add_argument("--n-movers", type=int, default=0, help="shared mode: movers per environment")
    p.add_argument(
        "--mover-policy", help="a checkpoint that steers the movers (COLREG-aware traffic) instead of random movers"
    )
    p.add_argument("--episodes", type=int, default=500, help="episodes (per density in single mode)")
    p.add_argument("--seed", type=int, default=EVAL_SEED, help="evaluation seed")
    p.add_argument("--min-steps", type=int, default=20, help="episodes shorter than this are excluded")
    p.add_argument(
        "--colregs",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="COLREG encoding of the grid (default: as the checkpoint was trained; on for baselines)",
    )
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


def trained_colregs(args: argparse.Namespace) -> bool:
    """The COLREG encoding to evaluate with: ``--colregs``/``--no-colregs``, else the checkpoint's own."""
    if args.colregs is not None:
        return args.colregs
    if args.policy != "checkpoint":
        return True
    from marine_pz.rl import load_checkpoint

    return bool(load_checkpoint(args.checkpoint)["env_config"].get("colregs", True))


def make_movers(args: argparse.Namespace):
    if args.mover_policy is None:
        return None
    from marine_pz.rl import PolicyMovers

    return PolicyMovers(args.mover_policy)


def evaluate(args: argparse.Namespace, config: EnvConfig, controller, movers) -> dict:
    """Outcome rates and COLREG compliance of ``args.episodes`` episodes of ``config``."""
    start = time.perf_counter()
    records = run_episodes(config, controller, args.episodes, args.seed, record=True, movers=movers)
    row = summarize(records.outcome, records.steps, args.min_steps)
    row.update(summarize_compliance(judge_records(records, config)))
    row["seconds"] = round(time.perf_counter() - start, 3)
    return row


def evaluate_single(args: argparse.Namespace) -> list[dict]:
    movers, colregs = make_movers(args), trained_colregs(args)
    behavior = "random" if movers is None else "policy"
    # One controller for every density, except the random baseline's, drawn afresh for each density so that
    # its figures do not depend on the other densities listed.
    shared = None if args.policy == "random" else make_controller(args)
    results = []
    for k in args.density:
        controller = shared if shared is not None else make_controller(args)
        if k < 0:
            raise SystemExit(f"--density must be non-negative, got {k}")
        if movers is not None and k == 0:
            raise SystemExit("--mover-policy needs movers: every --density must be at least 1")
        config = EnvConfig.from_flat(n_movers=k, n_static=k, colregs=colregs, mover_behavior=behavior)
        results.append({"density": k, **evaluate(args, config, controller, movers)})
    return results


def evaluate_shared(args: argparse.Namespace) -> dict:
    for name, low in (("n_agents", 1), ("n_static", 0), ("n_movers", 0)):
        if getattr(args, name) < low:
            raise SystemExit(f"--{name.replace('_', '-')} must be at least {low}, got {getattr(args, name)}")
    movers = make_movers(args)
    if movers is not None and args.n_movers == 0:
        raise SystemExit("--mover-policy needs movers: pass --n-movers N")
    config = EnvConfig.from_flat(n_agents=args.n_agents, n_static=args.n_static, n_movers=args.n_movers,
                                 colregs=trained_colregs(args),
                                 mover_behavior="random" if movers is None else "policy")  # fmt: skip
    row = evaluate(args, config, make_controller(args), movers)
    row["ship_ship_collision"] = row.pop("ship_collision")
    row["ship_ship_collision_all"] = row.pop("ship_collision_all")
    row["agent_episodes"] = row.pop("episodes")
    head = {k: row.pop(k) for k in SHARED_KEYS}
    return {**head, "n_agents": args.n_agents, "n_static": args.n_static, "n_movers": args.n_movers,
            "colregs": config.colreg.colregs, "episodes": args.episodes, **row}  # fmt: skip


def _cell(value) -> str:
    text = "-" if value is None else f"{value:.2f}" if isinstance(value, float) else str(value)
    return f"{text:>14}"


def _with_count(value, count: int) -> str:
    """A percentage and, in parentheses, the number of encounters it is over."""
    return f"{_cell(value).strip()} ({count})"


def print_table(results: list[dict], title: str) -> None:
    """The paper's rows, one column per density, then the COLREG compliance."""
    print(title)
    header = f"{'density':<28}" + "".join(_cell(r["density"]) for r in results)
    print(header)
    print("-" * len(header))
    for key, label in [*ROWS, ("", "all episodes:"), *ALL_ROWS, ("colreg_compliance", "COLREG compliance %")]:
        print((f"{label:<28}" + "".join(_cell(r[key]) if key else "" for r in results)).rstrip())
    for name in ("head_on", "give_way", "overtaking", "stand_on"):
        cells = [_with_count(r["compliance_by_class"][name], r["encounters"][name]) for r in results]
        print(f"{'  ' + name + ' % (encounters)':<28}" + "".join(f"{c:>14}" for c in cells))
    risk = [_with_count(r["at_risk"]["colreg_compliance"], r["at_risk"]["encounters"]["total"]) for r in results]
    print(f"{'  at risk % (encounters)':<28}" + "".join(f"{c:>14}" for c in risk))
    for side in ("port", "starboard"):
        cells = [_side_cell(r, side) for r in results]
        print(f"{'  head_on from ' + side + ' %':<28}" + "".join(f"{c:>14}" for c in cells))
        for band in results[0]["head_on_by_bearing_at_start"][side]:
            cells = [_side_cell(r, side, band) for r in results]
            print(f"{'    |bearing| ' + band + ' deg':<28}" + "".join(f"{c:>14}" for c in cells))
    print(f"{'seconds':<28}" + "".join(_cell(r["seconds"]) for r in results))


def _side_cell(part: dict, side: str, band: str | None = None) -> str:
    """Head-on compliance and count for the encounters that started with the other ship on ``side`` (and,
    given ``band``, at a bearing from the bow in that band)."""
    split = part["head_on_by_side_at_start"][side] if band is None else part["head_on_by_bearing_at_start"][side][band]
    return _with_count(split["compliance"], split["encounters"])


def print_shared(row: dict, title: str) -> None:
    print(title)
    figures = [("accuracy", "accuracy %"), ("mean_steps", "mean time step"),
               ("ship_ship_collision", "ship-ship collision %"), ("static_collision", "static collision %"),
               ("wall_collision", "wall collision %"), ("timeout", "timeout %")]  # fmt: skip
    rows = [*figures, ("agent_episodes", "agent-episodes"), ("excluded", "excluded (< 20 steps)"),
            ("", "all agent-episodes:"), *over_all_episodes(figures)]  # fmt: skip
    for key, label in rows:
        print(f"{label:<32}{_cell(row[key])}" if key else label)
    for label, part in (("COLREG compliance %", row), ("COLREG compliance at risk %", row["at_risk"])):
        print(f"{label:<32}{_cell(part['colreg_compliance'])}")
        for name in ("head_on", "give_way", "overtaking", "stand_on"):
            cell = _with_count(part["compliance_by_class"][name], part["encounters"][name])
            print(f"{'  ' + name + ' % (encounters)':<32}{cell:>14}")
        for side in ("port", "starboard"):
            print(f"{'    head_on from ' + side + ' %':<32}{_side_cell(part, side):>14}")
            for band in part["head_on_by_bearing_at_start"][side]:
                print(f"{'      |bearing| ' + band + ' deg':<32}{_side_cell(part, side, band):>14}")
    print(f"{'seconds':<32}{_cell(row['seconds'])}")


def main(argv: list[str] | None = None) -> list[dict] | dict:
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise SystemExit(f"--episodes must be positive, got {args.episodes}")
    name = args.checkpoint if args.policy == "checkpoint" else args.policy
    if args.mode == "shared":
        result = evaluate_shared(args)
        print_shared(result, f"{name}: {args.episodes} episodes of {args.n_agents} agents, {args.n_static} static, "
                             f"{args.n_movers} movers, seed {args.seed}")  # fmt: skip
    else:
        result = evaluate_single(args)
        print_table(result, f"{name}: {args.episodes} episodes per density, seed {args.seed}")
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
