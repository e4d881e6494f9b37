"""The judge on recorded episodes: the reward charges what the evaluation finds; the CSV command."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

import marine_pz
from marine_pz.core.config import EnvConfig
from marine_pz.eval import GoalSeeker, judge_records, judge_tracks, run_episodes
from marine_pz.eval.judge import main, read_tracks_csv
from marine_pz.rules import violation_names
from marine_pz.world import World

ROOT = Path(__file__).resolve().parents[2]


class NoisyGoalSeeker(GoalSeeker):
    """Steers for the goal, with a random action a third of the time: encounters of every kind, and breaches."""

    def __init__(self, seed: int) -> None:
        super().__init__()
        self.rng = np.random.default_rng(seed)

    def actions(self, world, grids):
        chosen = super().actions(world, grids)
        noise = self.rng.integers(0, 5, chosen.shape)
        return np.where(self.rng.random(chosen.shape) < 0.35, noise, chosen)


@pytest.mark.parametrize(("n_agents", "n_movers"), [(4, 0), (4, 3), (8, 2)])
def test_the_reward_charges_exactly_the_violations_the_judge_finds_in_the_recorded_tracks(n_agents, n_movers):
    config = EnvConfig.from_flat(n_agents=n_agents, n_movers=n_movers, n_static=3, colreg_penalty=1.0)
    world = World(config, 48, rng=np.random.default_rng(7))
    world.reset()
    charged: Counter = Counter()
    base = EnvConfig.from_flat(n_agents=n_agents, n_movers=n_movers, n_static=3)

    class Charges(NoisyGoalSeeker):
        def actions(self, w, grids):  # read the previous step's charges before choosing the next actions
            for e, a, j in zip(*np.nonzero(w.colreg_charges), strict=True):
                charged.update(
                    (e, w.ship_names[a], w.ship_names[j], v) for v in violation_names(w.colreg_charges[e, a, j])
                )
            return super().actions(w, grids)

    records = run_episodes(config, Charges(3), world=world, record=True)
    for e, a, j in zip(*np.nonzero(world.colreg_charges), strict=True):  # the last step's
        charged.update(
            (e, world.ship_names[a], world.ship_names[j], v) for v in violation_names(world.colreg_charges[e, a, j])
        )
    found = Counter((r.env, r.own, r.other, v) for r in judge_records(records, base) for v in r.violations)
    assert sum(found.values()) > 50  # the episodes hold plenty of breaches of several kinds
    assert len({k[3] for k in found}) >= 5
    assert charged == found
    # The reward holds them: -colreg_penalty for each.
    assert sum(charged.values()) == int(sum(found.values()))


def test_judge_records_equals_judge_tracks_world_by_world():
    config = EnvConfig.from_flat(n_agents=3, n_movers=2, n_static=2)
    records = run_episodes(config, NoisyGoalSeeker(5), 12, seed=3, record=True)
    batch = judge_records(records, config)
    T = len(records.trajectories)
    for e in range(12):
        tracks = {}
        for i, name in enumerate(["ship_0", "ship_1", "ship_2", "mover_0", "mover_1"]):
            arr = np.array([records.trajectories[t][e, i] for t in range(T)])
            if i < 3:
                present = np.array([records.alive[t][e, i] or (t > 0 and records.alive[t - 1][e, i]) for t in range(T)])
                arr[~present] = np.nan
            tracks[name] = arr
        one = judge_tracks(tracks, judged=["ship_0", "ship_1", "ship_2"])
        mine = [r for r in batch if r.env == e]
        assert [(r.own, r.other, r.onset, r.violations) for r in one] == [(r.own, r.other, r.onset, r.violations)
                                                                          for r in mine]  # fmt: skip
    assert any(r.other.startswith("mover_") for r in batch) and not any(r.own.startswith("mover_") for r in batch)


def test_the_parallel_env_reports_the_charges_in_its_infos():
    env = marine_pz.parallel_env(n_agents=4, n_movers=0, n_static=0, colreg_penalty=2.0)
    seeker = NoisyGoalSeeker(1)
    penalised = 0
    for seed in range(6):
        env.reset(seed=seed)
        while env.agents:
            acts = seeker.actions(env.world, None)[0]
            _, rewards, _, _, infos = env.step({a: int(acts[int(a[5:])]) for a in env.agents})
            for agent, info in infos.items():
                outcome = info["outcome"]
                base = {None: 0.0, "goal": 5.0, "timeout": 0.0}.get(outcome, -1.0)
                assert rewards[agent] == pytest.approx(base - 2.0 * len(info["colreg_violations"]))
                penalised += len(info["colreg_violations"])
    assert penalised > 0


# ---------------------------------------------------------------------- the CSV command
def write(path: Path, rows: list[str]) -> Path:
    path.write_text("\n".join(rows) + "\n")
    return path


def head_on_csv(path: Path, every: float = 1.0) -> Path:
    """Two ships on reciprocal courses, 20 m apart abeam at t = 50 s, sampled every ``every`` seconds."""
    rows = ["t,ship,x,y,heading,speed"]
    for t in np.arange(0.0, 80.0 + 1e-9, every):
        rows.append(f"{t:g},own,175,{3 * t:g},0,3")
        rows.append(f"{t:g},other,195,{300 - 3 * t:g},180,3")
    return write(path, rows)


def test_the_command_judges_a_small_file(tmp_path, capsys):
    result = main([str(head_on_csv(tmp_path / "t.csv")), "--json"])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out == json.loads(json.dumps(result))
    assert out["encounters"] == 2 and out["colreg_compliance"] == 0.0
    assert {r["own"] for r in out["records"]} == {"own", "other"}
    assert all(r["violations"] == ["too_close", "starboard_to_starboard", "no_starboard_turn"] for r in out["records"])
    main([str(tmp_path / "t.csv")])
    table = capsys.readouterr().out
    assert "starboard_to_starboard" in table and "COLREG compliance: 0.00 % of 2 encounters" in table
    main([str(tmp_path / "t.csv"), "--json", "--safe_distance", "15", "--judged", "own"])  # a judge field, one ship
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["violations"] for r in out["records"]] == [["starboard_to_starboard", "no_starboard_turn"]]


def test_the_command_resamples_to_one_second_steps(tmp_path):
    every_second, _ = read_tracks_csv(head_on_csv(tmp_path / "a.csv", 1.0))
    every_four, t0 = read_tracks_csv(head_on_csv(tmp_path / "b.csv", 4.0))
    assert t0 == 0.0 and every_four["own"].shape == every_second["own"].shape == (81, 4)
    np.testing.assert_allclose(every_four["own"], every_second["own"], atol=1e-9)
    # Headings are interpolated on the circle: 350° then 10° two seconds later pass through 0°.
    tracks, _ = read_tracks_csv(write(tmp_path / "c.csv", ["t,ship,x,y,heading,speed", "10,a,0,0,350,2",
                                                           "12,a,0,4,10,2", "11,b,5,5,90,1"]))  # fmt: skip
    np.testing.assert_allclose(tracks["a"][:, 2], [350.0, 0.0, 10.0])
    assert np.isnan(tracks["b"][[0, 2]]).all() and tracks["b"][1].tolist() == [5.0, 5.0, 90.0, 1.0]


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (["t,ship,x,y,speed", "0,a,0,0,3"], "row 1: missing column(s) 'heading'"),
        (["t,ship,x,y,heading,speed", "0,a,0,0,0,3", "1,a,0,x,0,3"], "row 3, column 'y': 'x' is not a number"),
        (["t,ship,x,y,heading,speed", "0,a,0,0,0,-1"], "row 2, column 'speed': '-1' is negative"),
        (["t,ship,x,y,heading,speed", "0,a,0,0,0,1", "0,a,1,1,0,1"], "row 3, column 't': ship 'a' has a second"),
        (["t,ship,x,y,heading,speed", "0,,0,0,0,1"], "row 2, column 'ship': empty ship name"),
        (["t,ship,x,y,heading,speed", "0,a,0,0,inf,1"], "row 2, column 'heading': 'inf' is not a finite number"),
        (["t,ship,x,y,heading,speed"], "no rows after the header"),
        ([""], "empty file"),
    ],
)
def test_bad_files_get_one_line_naming_the_row_and_column(tmp_path, rows, message):
    path = write(tmp_path / "bad.csv", rows)
    proc = subprocess.run([sys.executable, "-m", "marine_pz.eval.judge", str(path)], capture_output=True, text=True,
                          cwd=ROOT)  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "bad.csv" in lines[0]


def test_the_command_refuses_a_bad_judge_value_and_a_missing_file(tmp_path):
    path = head_on_csv(tmp_path / "t.csv")
    proc = subprocess.run([sys.executable, "-m", "marine_pz.eval.judge", str(path), "--risk_steps", "0"],
                          capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert proc.returncode == 2 and "risk_steps" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "marine_pz.eval.judge", str(tmp_path / "none.csv")],
                          capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert proc.returncode == 2 and "none.csv" in proc.stderr and "Traceback" not in proc.stderr
