"""marine_pz.rl.train and marine_pz.rl.cli: the training run's log, its periodic-evaluation callback and the
trainers' command line, called from Python."""

from __future__ import annotations

import csv
import dataclasses

import pytest

from marine_pz.rl.cli import parse_config
from marine_pz.rl.ppo import PRESETS, SHARED_PRESETS
from marine_pz.rl.train import CSV_FIELDS, RunLog, train

TINY = dataclasses.replace(
    PRESETS["fast"], n_envs=8, rollout_steps=16, total_steps=256, hidden=(16, 16), torch_threads=1,
    eval_every_s=0.001, progress=False, precision="float32",
)  # fmt: skip
"""Two updates of 128 agent-steps, a periodic evaluation due after each."""


def test_a_resumed_log_is_on_disk_before_the_first_new_row(tmp_path):
    # A run killed (SIGKILL) right after resuming, before it appends a row, must not lose its history: the
    # kept rows replace the file before the log is handed back.
    path = tmp_path / "progress.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        writer.writerows({"update": u, "global_step": 100 * u} for u in (1, 2, 3, 4))
    log = RunLog(tmp_path, resume_step=300)  # the checkpoint was written at step 300; row 4 is stale
    try:
        on_disk = list(csv.DictReader(path.open()))  # what a kill at this point would leave
        assert [int(r["global_step"]) for r in on_disk] == [100, 200, 300]
        log.write({"update": 4, "global_step": 400})
        assert [int(r["global_step"]) for r in csv.DictReader(path.open())] == [100, 200, 300, 400]
    finally:
        log.close()
    assert not (tmp_path / "progress.csv.tmp").exists()


def test_the_periodic_evaluation_is_the_caller_s_callback(tmp_path):
    calls = []

    def evaluate(ppo):
        calls.append(ppo.counters.global_step)
        return {"accuracy": 42.0, "mean_steps": 7.5}

    final = train(dataclasses.replace(TINY, out=str(tmp_path / "with")), evaluate=evaluate)
    assert final == tmp_path / "with" / "final.pt" and final.is_file()
    rows = list(csv.DictReader((tmp_path / "with" / "progress.csv").open()))
    assert calls == [int(r["global_step"]) for r in rows] == [128, 256]
    assert all(r["eval_accuracy"] == "42.0" and r["eval_mean_steps"] == "7.5" for r in rows)
    train(dataclasses.replace(TINY, out=str(tmp_path / "without")))  # no callback: no evaluation
    rows = list(csv.DictReader((tmp_path / "without" / "progress.csv").open()))
    assert len(rows) == 2 and all(r[f] == "" for r in rows for f in CSV_FIELDS if f.startswith("eval_"))


def test_the_environment_flags_set_the_config_s_overrides():
    cfg, _ = parse_config(SHARED_PRESETS, "fast", "test", ["--n-agents", "3", "--no-colregs", "--colreg-penalty",
                                                            "0.5", "--env", "fair_start=always", "--env",
                                                            "cone_half_angle=30", "--n-envs", "4"])  # fmt: skip
    assert cfg.env == {"n_agents": 3, "n_movers": 0, "n_static": 3, "colregs": False, "colreg_penalty": 0.5,
                       "fair_start": "always", "cone_half_angle": 30}  # fmt: skip
    assert cfg.n_envs == 4 and cfg.env_config.grid.cone_half_angle == 30.0 and cfg.env_config.world.n_agents == 3
    with pytest.raises(SystemExit, match="no_such_field"):
        parse_config(SHARED_PRESETS, "fast", "test", ["--env", "no_such_field=1"])
    with pytest.raises(SystemExit, match="FIELD=VALUE"):
        parse_config(SHARED_PRESETS, "fast", "test", ["--env", "fair_start"])
