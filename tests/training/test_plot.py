"""training/plot.py: the training-curve (Fig. 7) and trajectory (Fig. 8) figures, run as the CLI would run them.

The figure code itself (``marine_pz.eval.curves``, ``marine_pz.eval.figures``): tests/eval/test_figures.py.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from marine_pz.eval.figures import play_scenario, write_scenarios
from marine_pz.rl.train import CSV_FIELDS

ROOT = Path(__file__).resolve().parents[2]
TRAINING = ROOT / "training"
PLOT = TRAINING / "plot.py"

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run_plot(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """``python training/plot.py ARGS`` from the repository root."""
    return subprocess.run(
        [sys.executable, str(PLOT), *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout, check=False
    )


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) of a PNG file, checking its signature and IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def assert_png(path: Path, min_bytes: int = 20_000, min_width: int = 800) -> None:
    assert path.is_file(), f"{path} was not written"
    width, height = png_size(path)
    assert width >= min_width and height >= 300, (width, height)
    assert path.stat().st_size >= min_bytes, path.stat().st_size


def load_plot_module():
    spec = importlib.util.spec_from_file_location("marine_pz_training_plot", PLOT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def progress_csv(tmp_path: Path) -> Path:
    """A synthetic progress.csv with training's header, 30 updates and an evaluation every 10th row."""
    path = tmp_path / "run_a" / "progress.csv"
    path.parent.mkdir()
    rng = np.random.default_rng(0)
    episodes = 0
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for u in range(1, 31):
            n = int(rng.integers(60, 120))
            episodes += n
            goal = min(95.0, 3.0 * u)
            fail = (100.0 - goal) / 4
            row = {name: "" for name in CSV_FIELDS}
            row.update(update=u, global_step=8192 * u, episodes=episodes, wall_time_s=1.1 * u, steps_per_s=7500.0,
                       goal_rate=goal, ship_rate=fail, static_rate=fail, wall_rate=fail, timeout_rate=fail,
                       episode_length=50 + 4 * u, policy_loss=-0.01, value_loss=0.1, entropy=1.5)  # fmt: skip
            if u % 10 == 0:
                row.update(eval_accuracy=goal + 2, eval_ship_collision=fail, eval_mean_steps=80.0)
            writer.writerow(row)
    return path


@pytest.mark.parametrize("x_axis", ["steps", "episodes", "wall_time"])
def test_curve_writes_a_png(progress_csv: Path, tmp_path: Path, x_axis: str):
    out = tmp_path / "figs" / f"curve_{x_axis}.png"
    result = run_plot("curve", "--csv", str(progress_csv), "--x", x_axis, "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout
    assert_png(out)


def test_curve_of_several_runs_and_a_log_axis(progress_csv: Path, tmp_path: Path):
    other = tmp_path / "run_b" / "progress.csv"
    other.parent.mkdir()
    lines = progress_csv.read_text().splitlines()
    other.write_text("\n".join(lines[:16]) + "\n")  # a shorter run
    out = tmp_path / "two.png"
    result = run_plot("curve", "--csv", str(progress_csv), "--csv", str(other), "--x", "episodes", "--logx",
                      "--window", "0", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert_png(out)


def test_curve_on_a_missing_file_names_it(tmp_path: Path):
    missing = tmp_path / "nowhere" / "progress.csv"
    result = run_plot("curve", "--csv", str(missing), "--out", str(tmp_path / "x.png"))
    assert result.returncode != 0
    assert str(missing) in result.stderr
    assert not (tmp_path / "x.png").exists()


def test_curve_on_a_foreign_csv_says_which_columns_it_expects(tmp_path: Path):
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("a,b\n1,2\n")
    result = run_plot("curve", "--csv", str(foreign), "--out", str(tmp_path / "x.png"))
    assert result.returncode != 0
    assert "none of the expected columns" in result.stderr and "goal_rate" in result.stderr


def test_trajectories_of_the_goal_seeker(tmp_path: Path):
    out = tmp_path / "traj" / "goal_seeker.png"
    result = run_plot("trajectories", "--policy", "goal_seeker", "--episodes", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout
    assert_png(out)


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A few PPO updates of training/single_agent.py with a tiny network."""
    out = tmp_path_factory.mktemp("tiny_run")
    command = [
        sys.executable, str(TRAINING / "single_agent.py"), "--total-steps", "2000", "--n-envs", "8",
        "--rollout-steps", "16", "--out", str(out), "--eval-every-s", "0", "--no-progress", "--hidden", "16", "16",
        "--torch-threads", "1",
    ]  # fmt: skip
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    assert (out / "final.pt").is_file()
    return out / "final.pt"


def test_trajectories_of_a_checkpoint(tiny_checkpoint: Path, tmp_path: Path):
    out = tmp_path / "ckpt.png"
    result = run_plot("trajectories", "--checkpoint", str(tiny_checkpoint), "--episodes", "2", "--seed", "3",
                      "--at", "0.5", "--cones", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    width, height = png_size(out)
    assert height > 900 and width > 900  # two rows of about 500 px each, stacked
    assert_png(out)


def test_trajectories_on_a_missing_checkpoint_names_it(tmp_path: Path):
    missing = tmp_path / "missing.pt"
    result = run_plot("trajectories", "--checkpoint", str(missing), "--out", str(tmp_path / "x.png"))
    assert result.returncode != 0
    assert str(missing) in result.stderr


def test_scenarios_draws_every_scenario_of_the_suite(tiny_checkpoint: Path, tmp_path: Path):
    from marine_pz.scenarios import list_scenarios

    out = tmp_path / "scenarios"
    result = run_plot("scenarios", "--checkpoint", str(tiny_checkpoint), "--out-dir", str(out), timeout=300)
    assert result.returncode == 0, result.stderr
    assert sorted(p.stem for p in out.glob("*.png")) == list_scenarios()
    for path in out.glob("*.png"):
        assert_png(path)
    lines = result.stdout.splitlines()
    for name in list_scenarios():  # the classes each agent first saw each other ship under
        (line,) = [x for x in lines if x.startswith(f"{name}: ")]
        assert "ship_0 " in line and " to " in line


def test_scenarios_with_policy_movers_and_unknown_names(tiny_checkpoint: Path, tmp_path: Path):
    from marine_pz.scenarios import scenario_path

    result = run_plot("scenarios", "--policy", "goal_seeker", "--scenario", "nope", "--out-dir", str(tmp_path))
    assert result.returncode != 0 and "unknown scenario(s) ['nope']" in result.stderr
    # The head-on mover, turned into COLREG-aware traffic, is driven by --mover-policy.
    module = load_plot_module()
    source = json.loads(scenario_path("head_on").read_text())
    source["ships"][1].update(behavior="policy", goal=[175.0, 20.0])
    args = module.build_parser().parse_args(["scenarios", "--policy", "goal_seeker", "--mover-policy",
                                             str(tiny_checkpoint), "--out-dir", str(tmp_path)])  # fmt: skip
    assert args.func is write_scenarios
    world, records = play_scenario("head_on_policy", source, checkpoint=args.checkpoint, policy=args.policy,
                                   mover_policy=args.mover_policy, seed=args.seed)  # fmt: skip
    assert world.n_policy_movers == 1 and len(records.trajectories) > 2


def test_imazu_draws_the_cases_and_refuses_unknown_ones(tiny_checkpoint: Path, tmp_path: Path):
    out = tmp_path / "imazu.png"
    result = run_plot("imazu", "--checkpoint", str(tiny_checkpoint), "--case", "1", "--case", "5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and str(out) in result.stdout
    result = run_plot("imazu", "--checkpoint", str(tiny_checkpoint), "--case", "23", "--out", str(out))
    assert result.returncode != 0 and "unknown Imazu case(s) [23]" in result.stderr
