"""A PPO training run: the loop, its log and its checkpoints (what ``training/single_agent.py`` and
``training/shared_ppo.py`` run).

A run writes into ``cfg.out``: ``progress.csv`` (one row per update), TensorBoard events, ``latest.pt``
(rewritten atomically every ``checkpoint_every_s`` seconds, at the end and on Ctrl-C) and, when the run
finishes, ``final.pt``. The periodic evaluation is the caller's: :func:`train` takes it as a callback (the
evaluation layer builds the trainers' own), so that learning never imports the evaluation.

tqdm and TensorBoard are imported only when a run starts.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from marine_pz.rl.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from marine_pz.rl.ppo import PPO, PPOConfig

__all__ = ["CSV_FIELDS", "Evaluation", "RunLog", "config_from_checkpoint", "print_config", "train"]

CSV_FIELDS = [
    "update", "global_step", "episodes", "wall_time_s", "steps_per_s",
    "goal_rate", "ship_rate", "static_rate", "wall_rate", "timeout_rate", "episode_length", "colreg_violations",
    "policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac", "explained_variance", "learning_rate",
    "eval_accuracy", "eval_ship_collision", "eval_static_collision", "eval_wall_collision", "eval_timeout",
    "eval_mean_steps", "eval_colreg_compliance",
]  # fmt: skip
"""The columns of ``progress.csv``, in order (the periodic evaluation's figures prefixed ``eval_``)."""

Evaluation = Callable[[PPO], dict[str, float]]
"""A periodic evaluation: the learner in, its figures out (logged with an ``eval_`` prefix)."""


def config_from_checkpoint(path: str) -> PPOConfig:
    """The :class:`PPOConfig` a checkpoint was trained with.

    Raises:
        SystemExit: the checkpoint's config names a field this version does not know.
    """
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
        """Append one update's row to the CSV (None and NaN as empty cells) and its numbers to TensorBoard."""
        self._csv.writerow({k: ("" if v is None or (isinstance(v, float) and math.isnan(v)) else v)
                            for k, v in row.items()})  # fmt: skip
        self._file.flush()
        step = int(row["global_step"])
        for key, value in row.items():
            if key not in ("update", "global_step") and isinstance(value, (int, float)) and not math.isnan(value):
                self._tb.add_scalar(key, value, step)
        self._tb.flush()

    def close(self) -> None:
        """Close the CSV file and the TensorBoard writer."""
        self._file.close()
        self._tb.close()


def train(cfg: PPOConfig, evaluate: Evaluation | None = None) -> Path:
    """Run (or resume) a PPO training run as ``cfg`` says; returns the final checkpoint's path.

    Args:
        cfg: the run's config (``cfg.resume`` continues a checkpoint, ``cfg.out`` is where it writes).
        evaluate: the periodic evaluation, called every ``cfg.eval_every_s`` seconds after an update, its
            figures logged as ``eval_<key>``; None: no periodic evaluation.

    Returns:
        ``final.pt`` when the run reached ``cfg.total_steps``, else (interrupted) ``latest.pt``.
    """
    from tqdm import tqdm

    out = Path(cfg.out)
    ppo = PPO(cfg)
    if cfg.resume:
        try:
            ppo.load_state_dict(load_checkpoint(cfg.resume))
        except CheckpointError as err:
            raise CheckpointError(f"--resume {cfg.resume}: {err}") from err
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
            if evaluate is not None and cfg.eval_every_s > 0 and time.monotonic() - last_eval >= cfg.eval_every_s:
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
    """Print the run's config on one line: the environment overrides first, then every other field."""
    values = dataclasses.asdict(cfg)
    values = {**values.pop("env"), **values}  # the environment overrides first, by field
    fields = ", ".join(f"{k}={v}" for k, v in values.items())
    source = f"resumed from {cfg.resume} (its own config, flags applied)" if cfg.resume else f"preset {preset}"
    print(f"{source}: {fields}", flush=True)
