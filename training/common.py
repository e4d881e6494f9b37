"""What the training scripts share: the preset-aware CLI, logging, periodic evaluation and checkpoints.

A run writes into ``cfg.out``: ``progress.csv`` (one row per update), TensorBoard events, ``latest.pt``
(rewritten atomically every ``checkpoint_every_s`` seconds, at the end and on Ctrl-C) and, when the run
finishes, ``final.pt``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from marine_pz.rl.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from marine_pz.rl.ppo import PPO, PPOConfig

EVAL_SEED = 2023
"""Fixed evaluation seed (evaluation worlds draw from [EVAL_SEED, 1], training worlds from [seed, 0])."""

CSV_FIELDS = [
    "update", "global_step", "episodes", "wall_time_s", "steps_per_s",
    "goal_rate", "ship_rate", "static_rate", "wall_rate", "timeout_rate", "episode_length", "colreg_violations",
    "policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac", "explained_variance", "learning_rate",
    "eval_accuracy", "eval_ship_collision", "eval_static_collision", "eval_wall_collision", "eval_timeout",
    "eval_mean_steps", "eval_colreg_compliance",
]  # fmt: skip


ENV_FLAGS = (
    ("--n-agents", "n_agents", int, "Learning ships per environment (1: the paper's single learner)."),
    ("--n-movers", "n_movers", int, "Random movers per environment (default: the density)."),
    ("--n-static", "n_static", int, "Static obstacles per environment (default: the density)."),
    ("--colreg-reading", "colreg_reading", str, 'The classes the grid encodes: "paper" (SPEC §6) or "rules" (the '
     "COLREG judge's roles of SPEC §10 while at risk of collision)."),
    ("--colreg-penalty", "colreg_penalty", float, "COLREG reward shaping: reward -colreg_penalty for each violation "
     "the judge (SPEC §10) charges, at the step it becomes certain; 0: the paper's reward."),
)  # fmt: skip
"""The trainers' flags for the environment overrides (``PPOConfig.env``): flag, field, type, help."""


def _env_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(add_help=False)
    for flag, name, kind, text in ENV_FLAGS:
        parser.add_argument(flag, dest=name, type=kind, default=None, help=text, metavar=kind.__name__.upper())
    parser.add_argument("--colregs", dest="colregs", action="store_true", default=None,
                        help="Encode the COLREGs in the grid (the default).")  # fmt: skip
    parser.add_argument("--no-colregs", dest="colregs", action="store_false", help="Do not encode them.")
    parser.add_argument(
        "--env",
        dest="env",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="Any other environment config field (repeatable), e.g. --env fair_start=always.",
    )
    return parser


def _env_value(text: str) -> Any:
    """A ``--env`` value: a number, true/false, none, or the string itself."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered in ("none", "null"):
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_config(presets: dict[str, PPOConfig], default: str, description: str, argv: list[str] | None = None):
    """``--preset NAME`` picks a preset; every other flag (one per :class:`PPOConfig` field, and the
    environment's :data:`ENV_FLAGS` and ``--env FIELD=VALUE``) overrides it.

    With ``--resume PATH`` the run's own config is read from the checkpoint first, so that the resumed run
    continues exactly; flags given alongside still override it (``--total-steps`` to extend a run).
    """
    import tyro

    argv = sys.argv[1:] if argv is None else argv
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--preset", choices=sorted(presets), default=None)
    pre.add_argument("--resume", default=None)
    known, rest = pre.parse_known_args(argv)
    if known.resume and known.preset is not None:
        raise SystemExit("--preset does not apply with --resume: the run's config comes from its checkpoint")
    known.preset = default if known.preset is None else known.preset
    base = presets[known.preset]
    if known.resume:
        base = config_from_checkpoint(known.resume)
        rest = [*rest, "--resume", known.resume]
    env_parser = _env_parser()
    env_args, rest = env_parser.parse_known_args(rest)
    overrides = {k: v for k, v in vars(env_args).items() if k != "env" and v is not None}
    for item in env_args.env:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise SystemExit(f"--env takes FIELD=VALUE, got {item!r}")
        overrides[name.strip()] = _env_value(value)
    if overrides:
        try:
            base = dataclasses.replace(base, env={**base.env, **overrides})
        except (TypeError, ValueError) as err:
            raise SystemExit(f"bad environment override: {err}") from None
    env_help = env_parser.format_help().split("options:", 1)[-1].rstrip()
    description += f"\n\nPresets: {', '.join(sorted(presets))} (--preset NAME, default {default})."
    description += f"\n\nThe environment (PPOConfig.env, over the density's world):{env_help}"
    return tyro.cli(PPOConfig, default=base, args=rest, description=description), known.preset


def config_from_checkpoint(path: str) -> PPOConfig:
    """The :class:`PPOConfig` a checkpoint was trained with."""
    try:
        return PPOConfig.from_dict(load_checkpoint(path)["config"])
    except ValueError as err:
        raise SystemExit(f"checkpoint {path} was trained with {err}") from None


class RunLog:
    """CSV rows and TensorBoard scalars of one run.

    A resumed run (``resume_step`` not None) keeps the rows up to the checkpoint's step and drops any written
    after it (by a run killed between two checkpoints), so the log has each update once.
    """

    def __init__(self, out: Path, resume_step: int | None = None) -> None:
        from torch.utils.tensorboard import SummaryWriter

        out.mkdir(parents=True, exist_ok=True)
        path = out / "progress.csv"
        kept: list[dict[str, str]] = []
        if resume_step is not None and path.exists():
            with path.open(newline="") as f:
                kept = [row for row in csv.DictReader(f) if int(row["global_step"]) <= resume_step]
        # The kept rows replace the file atomically before anything is appended: a run killed at any point
        # after this leaves either the old log or the kept rows on disk, never an empty file.
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(kept)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        self._file = path.open("a", newline="")
        self._csv = csv.DictWriter(self._file, fieldnames=CSV_FIELDS, extrasaction="ignore")
        purge = None if resume_step is None else resume_step + 1
        self._tb = SummaryWriter(str(out / "tb"), purge_step=purge)

    def write(self, row: dict[str, Any]) -> None:
        self._csv.writerow({k: ("" if v is None or (isinstance(v, float) and math.isnan(v)) else v)
                            for k, v in row.items()})  # fmt: skip
        self._file.flush()
        step = int(row["global_step"])
        for key, value in row.items():
            if key not in ("update", "global_step") and isinstance(value, (int, float)) and not math.isnan(value):
                self._tb.add_scalar(key, value, step)
        self._tb.flush()

    def close(self) -> None:
        self._file.close()
        self._tb.close()


def evaluate_now(ppo: PPO, density: int | None, episodes: int, compliance: bool = False) -> dict[str, float]:
    """A deterministic evaluation of the current policy (the paper's protocol).

    Args:
        ppo: the learner.
        density: play at this paper density (k static obstacles, k random movers), or in the training world
            itself when None (the shared trainer).
        episodes: environments, one episode each.
        compliance: also judge the COLREG compliance of the agents' encounters (``colreg_compliance``).
    """
    from marine_pz.eval import PolicyController, compliance_summary, judge_records, run_episodes, summarize
    from marine_pz.rl.policy import Policy, PolicyMovers
    from marine_pz.rl.ppo import env_config_of

    policy = Policy(ppo.model, ppo.obs_dim, ppo.cfg.frame_stack, deterministic=True)
    config = env_config_of(ppo.cfg, density)
    movers = PolicyMovers(ppo.movers.policy) if ppo.movers is not None else None
    records = run_episodes(config, PolicyController(policy), episodes, EVAL_SEED, record=compliance, movers=movers)
    ppo.model.train()
    row = summarize(records.outcome, records.steps)
    if compliance:
        row["colreg_compliance"] = compliance_summary(judge_records(records, config))["colreg_compliance"]
    return row


def train(cfg: PPOConfig, evaluate: Callable[[PPO], dict[str, float]] | None = None) -> Path:
    """Run (or resume) a PPO training run as ``cfg`` says; returns the final checkpoint's path."""
    from tqdm import tqdm

    out = Path(cfg.out)
    ppo = PPO(cfg)
    if cfg.resume:
        try:
            ppo.load_state_dict(load_checkpoint(cfg.resume))
        except CheckpointError as err:
            raise CheckpointError(f"--resume {cfg.resume}: {err}") from err
    evaluate = evaluate or (lambda p: evaluate_now(p, cfg.eval_density, cfg.eval_episodes))
    log = RunLog(out, resume_step=ppo.counters.global_step if cfg.resume else None)
    latest = out / "latest.pt"
    stop = {"now": False}

    def on_sigint(signum, frame):  # finish the update in flight, then save and leave
        stop["now"] = True

    previous = signal.signal(signal.SIGINT, on_sigint)
    last_ckpt = last_eval = time.monotonic()
    mark = time.perf_counter()
    bar = tqdm(total=cfg.total_steps, initial=min(ppo.counters.global_step, cfg.total_steps), unit="step",
               disable=not cfg.progress, dynamic_ncols=True, smoothing=0.1)  # fmt: skip
    try:
        while ppo.counters.global_step < cfg.total_steps and not stop["now"]:
            before, start = ppo.counters.global_step, time.perf_counter()
            stats = ppo.iteration()
            trained = time.perf_counter()
            row = {**stats, "update": ppo.counters.updates, "global_step": ppo.counters.global_step,
                   "episodes": ppo.counters.episodes,
                   "steps_per_s": (ppo.counters.global_step - before) / (trained - start)}  # fmt: skip
            if cfg.eval_every_s > 0 and time.monotonic() - last_eval >= cfg.eval_every_s:
                row.update({f"eval_{k}": v for k, v in evaluate(ppo).items()})
                last_eval = time.monotonic()
            now = time.perf_counter()  # wall-clock since the last row: training, evaluation, logging, saving
            ppo.counters.wall_time += now - mark
            mark = now
            row["wall_time_s"] = round(ppo.counters.wall_time, 2)
            log.write(row)
            bar.update(ppo.counters.global_step - before)
            bar.set_postfix(goal=f"{stats['goal_rate']:.1f}%", sps=f"{row['steps_per_s']:.0f}",
                            eval=f"{row.get('eval_accuracy', float('nan')):.1f}%")  # fmt: skip
            if time.monotonic() - last_ckpt >= cfg.checkpoint_every_s:
                save_checkpoint(ppo.state_dict(), latest)
                last_ckpt = time.monotonic()
        save_checkpoint(ppo.state_dict(), latest)
        if ppo.counters.global_step >= cfg.total_steps:
            final = save_checkpoint(ppo.state_dict(), out / "final.pt")
            bar.write(f"done: {ppo.counters.global_step} agent-steps, checkpoint {final}")
            return final
        bar.write(f"interrupted: saved {latest}; continue with --resume {latest}")
        return latest
    finally:
        signal.signal(signal.SIGINT, previous)
        bar.close()
        log.close()


def print_config(cfg: PPOConfig, preset: str) -> None:
    values = dataclasses.asdict(cfg)
    values = {**values.pop("env"), **values}  # the environment overrides first, by field
    fields = ", ".join(f"{k}={v}" for k, v in values.items())
    source = f"resumed from {cfg.resume} (its own config, flags applied)" if cfg.resume else f"preset {preset}"
    print(f"{source}: {fields}", flush=True)


__all__ = ["EVAL_SEED", "RunLog", "config_from_checkpoint", "evaluate_now", "parse_config", "print_config", "train"]
