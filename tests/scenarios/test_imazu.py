"""The Imazu problem set: every case loads, runs to its common collision point in the World, and fits its arena."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

import marine_pz
from marine_pz.envs.parallel import make_world_config
from marine_pz.scenarios import IMAZU_CASES, IMAZU_DESCRIPTIONS, imazu
from marine_pz.world import OUTCOME_NAMES, World
from marine_pz.world.scenario import load_scenario

HORIZON = 120.0  # m, the default observation horizon
SHIP = OUTCOME_NAMES.index("ship")


def expected_targets(case: int) -> int:
    """Imazu's set: cases 1-4 have one target ship, 5-11 two, 12-22 three."""
    return 1 if case <= 4 else 2 if case <= 11 else 3


def run_world(scenario: dict, steps: int, **fields) -> tuple[World, list[np.ndarray], list[int]]:
    """Step a one-environment World built from ``scenario`` with action 0 (keep), config ``fields`` on top.

    Returns the world, the positions (N, 2) (m) after each step and the own ship's outcome code of each step.
    """
    config, sc = make_world_config(scenario, None, fields)
    world = World(config, 1, rng=np.random.default_rng(0), scenario=sc)
    world.reset()
    positions, outcomes = [], []
    for _ in range(steps):
        result = world.step(np.zeros((1, 1), dtype=np.int64))
        positions.append(np.stack([world.x[0], world.y[0]], axis=1))
        outcomes.append(int(result.outcome[0, 0]))
    return world, positions, outcomes


def start_distances(scenario: dict) -> list[float]:
    ships = scenario["ships"]
    return [math.hypot(a["x"] - b["x"], a["y"] - b["y"]) for a, b in itertools.combinations(ships, 2)]


def test_the_set_has_22_cases_each_described():
    assert IMAZU_CASES == tuple(range(1, 23))
    assert set(IMAZU_DESCRIPTIONS) == set(IMAZU_CASES)
    assert all(isinstance(d, str) and d for d in IMAZU_DESCRIPTIONS.values())


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_case_loads_with_its_targets(case):
    scenario = imazu(case)
    assert json.loads(json.dumps(scenario)) == scenario  # plain JSON
    sc = load_scenario(scenario)
    assert sc.n_agents == 1 and sc.n_static == 0
    assert sc.n_movers == expected_targets(case)
    assert sc.mover_behavior == ("constant",) * sc.n_movers
    assert sc.agent_state[0, 2] == 0.0  # the own ship heads north
    np.testing.assert_array_equal(sc.mover_state[:, 4], 0.0)  # no rudder: straight courses


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_every_ship_reaches_the_common_point_at_time_to_collision(case):
    """In the World, nobody manoeuvring: every ship is one step short of the arena's centre after T - 1 steps and on
    it (1e-6 m) after T. A 1 mm hitbox keeps the own ship's episode going until the ships meet, at step T."""
    scenario, steps = imazu(case), 60  # the default time_to_collision (s), in 1 s steps
    centre = scenario["size"] / 2
    speeds = np.array([ship["speed"] for ship in scenario["ships"]])
    _, positions, outcomes = run_world(scenario, steps, hitbox_radius=1e-3)
    before = np.hypot(*(positions[steps - 2] - centre).T)
    np.testing.assert_allclose(before, speeds, atol=1e-6)
    np.testing.assert_allclose(positions[steps - 1], centre, rtol=0, atol=1e-6)
    assert outcomes[: steps - 1] == [0] * (steps - 1) and outcomes[steps - 1] == SHIP


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_keeping_course_ends_in_a_ship_collision(case):
    """With the default 13 m hitbox the own ship's episode ends by collision, at the latest when all meet."""
    _, _, outcomes = run_world(imazu(case), 60)
    ended = [o for o in outcomes if o]
    assert ended == [SHIP]


@pytest.mark.parametrize(("speed", "time_to_collision", "ratio"), [(2.0, 45, 0.25), (4.5, 70, 0.7)])
def test_other_speeds_and_times_meet_on_time(speed, time_to_collision, ratio):
    for case in (3, 17, 21):
        scenario = imazu(case, speed, time_to_collision=time_to_collision, overtaken_speed_ratio=ratio)
        _, positions, _ = run_world(scenario, time_to_collision, hitbox_radius=1e-3)
        np.testing.assert_allclose(positions[-1], scenario["size"] / 2, rtol=0, atol=1e-6)


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_starts_and_goal_lie_inside_the_arena_with_the_margin(case):
    for kwargs in ({}, {"goal_distance": 300.0, "margin": 35.0}, {"time_to_collision": 100.0}):
        scenario = imazu(case, **kwargs)
        size, margin = scenario["size"], kwargs.get("margin", 20.0)
        points = [(s["x"], s["y"]) for s in scenario["ships"]] + [tuple(scenario["ships"][0]["goal"])]
        for x, y in points:
            assert margin - 1e-9 <= x <= size - margin + 1e-9 and margin - 1e-9 <= y <= size - margin + 1e-9
    assert imazu(case)["size"] == 400.0


def test_goal_is_on_the_own_course_past_the_point():
    own = imazu(1, goal_distance=150.0)["ships"][0]
    centre = imazu(1, goal_distance=150.0)["size"] / 2
    assert own["goal"] == [own["x"], centre + 150.0] and own["x"] == centre


def test_overtaken_ship_is_ahead_on_the_same_course_at_its_ratio():
    own, slow = imazu(3, 3.0, overtaken_speed_ratio=0.5)["ships"]
    assert slow["heading"] == own["heading"] == 0.0 and slow["speed"] == 1.5
    assert slow["x"] == own["x"] and slow["y"] - own["y"] == pytest.approx(0.5 * 3.0 * 60)


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_start_separation_follows_the_course_difference(case):
    """Ships at the same speed whose courses differ by Δ start 2·v·T·sin(Δ/2) apart. At the defaults the pairs
    inside the 120 m horizon are exactly those with Δ < 40° (documented: the set's fine crossings and the
    overtaken ship); none starts inside the 13 m hitbox."""
    scenario = imazu(case)
    ships, run = scenario["ships"], 3.0 * 60
    for (a, b), d in zip(itertools.combinations(ships, 2), start_distances(scenario), strict=True):
        delta = abs((a["heading"] - b["heading"] + 180.0) % 360.0 - 180.0)
        if a["speed"] == b["speed"]:
            assert d == pytest.approx(2 * run * math.sin(math.radians(delta) / 2))
        assert (d <= HORIZON) == (delta < 40.0)
        assert d > 13.0


@pytest.mark.parametrize("case", IMAZU_CASES)
def test_a_long_enough_time_starts_every_pair_outside_the_horizon(case):
    assert min(start_distances(imazu(case, time_to_collision=230))) > HORIZON
    assert imazu(case, time_to_collision=230)["size"] == 1420.0


@pytest.mark.parametrize("case", [1, 2, 4, 5, 8, 16])
def test_cases_without_fine_crossings_start_out_of_the_horizon(case):
    assert min(start_distances(imazu(case))) > HORIZON


def test_relative_bearings_match_the_table():
    """β = -sign(Δ)·(90° - |Δ|/2) for a target at the own speed; the overtaken ship is dead ahead."""

    def bearings(case):
        own, *targets = imazu(case)["ships"]
        return [round(math.degrees(math.atan2(t["x"] - own["x"], t["y"] - own["y"])), 6) for t in targets]

    assert bearings(1) == [0.0] and bearings(2) == [45.0] and bearings(3) == [0.0] and bearings(4) == [-67.5]
    assert bearings(8) == [0.0, -45.0]
    assert bearings(18) == [22.5, 82.5, 75.0]
    assert bearings(13) == [0.0, -85.0, -67.5]


def test_an_imazu_case_runs_in_the_parallel_env():
    env = marine_pz.parallel_env(scenario=imazu(5))
    obs, infos = env.reset(seed=0)
    assert list(obs) == ["ship_0"] and infos["ship_0"]["y"] == 20.0
    env.close()


@pytest.mark.parametrize("case", [0, 23, -1, 1.0, "1", True, None])
def test_unknown_cases_are_rejected_with_the_range(case):
    with pytest.raises(ValueError, match=r"case must be an integer from 1 to 22"):
        imazu(case)


def test_numpy_integer_cases_are_accepted():
    assert imazu(np.int64(7)) == imazu(7)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"speed": 0.0}, "speed"),
        ({"speed": -3.0}, "speed"),
        ({"speed": math.nan}, "speed"),
        ({"speed": "3"}, "speed"),
        ({"time_to_collision": 0}, "time_to_collision"),
        ({"time_to_collision": math.inf}, "time_to_collision"),
        ({"goal_distance": -1.0}, "goal_distance"),
        ({"overtaken_speed_ratio": 0.0}, "overtaken_speed_ratio"),
        ({"overtaken_speed_ratio": 1.0}, "overtaken_speed_ratio"),
        ({"margin": -5.0}, "margin"),
        ({"margin": True}, "margin"),
    ],
)
def test_bad_parameters_are_rejected_by_name(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        imazu(1, **kwargs)
