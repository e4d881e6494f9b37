"""The scenario format: validation errors name the ship and the field; resets start from exactly the state."""

import copy
import json

import numpy as np
import pytest

import marine_pz
from marine_pz.world.scenario import load_scenario

SCENARIO = {
    "size": 350.0,
    "ships": [
        {"role": "agent", "x": 175, "y": 40, "heading": 0, "speed": 3, "goal": [175, 310]},
        {"role": "mover", "behavior": "constant", "x": 175, "y": 300, "heading": 180, "speed": 3},
        {"role": "mover", "behavior": "random", "x": 250, "y": 200, "heading": 270, "speed": 2.5, "rudder": 5},
        {"role": "static", "x": 120, "y": 160},
    ],
}


def broken(index, **change):
    s = copy.deepcopy(SCENARIO)
    for key, value in change.items():
        if value is None:
            del s["ships"][index][key]
        else:
            s["ships"][index][key] = value
    return s


def test_valid_scenario_loads():
    sc = load_scenario(SCENARIO)
    assert (sc.n_agents, sc.n_movers, sc.n_static, sc.size) == (1, 2, 1, 350.0)
    assert sc.mover_behavior == ("constant", "random")
    np.testing.assert_array_equal(sc.agent_goal, [[175, 310]])
    assert sc.mover_state[1].tolist() == [250, 200, 270, 2.5, 5]


@pytest.mark.parametrize(
    ("scenario", "ship", "field"),
    [
        (broken(3, role="buoy"), 3, "role"),
        (broken(3, role=["static"]), 3, "role"),
        (broken(1, behavior=["random"]), 1, "behavior"),
        (broken(0, colour="red"), 0, "colour"),
        (broken(3, heading=10), 3, "heading"),  # a static has no heading
        (broken(0, speed=None), 0, "speed"),
        (broken(1, behavior=None), 1, "behavior"),
        (broken(1, behavior="zigzag"), 1, "behavior"),
        (broken(0, x=400), 0, "x"),
        (broken(3, y=-1), 3, "y"),
        (broken(0, speed=6), 0, "speed"),
        (broken(0, speed=0.5), 0, "speed"),
        (broken(0, goal=None), 0, "goal"),
        (broken(0, goal=[175]), 0, "goal"),
        (broken(0, goal=[175, 400]), 0, "goal"),
        (broken(0, goal=[175, 50]), 0, "goal"),  # within the goal radius of the start
        (broken(2, x=125, y=165), 3, "x"),  # mover 2 inside static 3's hitbox
        (broken(2, rudder=30), 2, "rudder"),
        (broken(0, heading="north"), 0, "heading"),
    ],
)
def test_malformed_scenarios_name_the_ship_and_field(scenario, ship, field):
    with pytest.raises(ValueError, match=rf"ship {ship}\b.*{field}|{field}.*ship {ship}\b"):
        load_scenario(scenario)


def test_scenario_level_errors():
    with pytest.raises(ValueError, match="agent"):
        load_scenario({"ships": [{"role": "static", "x": 1, "y": 1}]})
    with pytest.raises(ValueError, match="ships"):
        load_scenario({"size": 100})
    with pytest.raises(ValueError, match="wind"):
        load_scenario({**SCENARIO, "wind": 3})
    with pytest.raises(ValueError, match="size"):
        load_scenario({**SCENARIO, "size": -1})


def test_scenario_file_and_bad_files(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(SCENARIO))
    assert load_scenario(path).n_movers == 2
    assert load_scenario(str(path)).n_static == 1
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_scenario(bad)
    with pytest.raises(ValueError, match="cannot read"):
        load_scenario(tmp_path / "missing.json")


def test_every_reset_starts_from_exactly_the_scenario():
    env = marine_pz.parallel_env(scenario=SCENARIO)
    obs, infos = env.reset(seed=1)
    info = infos["ship_0"]
    assert (info["x"], info["y"], info["heading"], info["speed"], info["rudder"]) == (175, 40, 0, 3, 0)
    w = env.world
    assert w.x[0].tolist() == [175, 175, 250] and w.heading[0].tolist() == [0, 180, 270]
    assert w.rudder[0].tolist() == [0, 0, 5] and (w.static_x[0, 0], w.static_y[0, 0]) == (120, 160)
    np.testing.assert_array_equal(obs["ship_0"], w.observe()[0, 0])  # the grid of that state
    for _ in range(10):
        env.step({"ship_0": 1})
    obs2, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs["ship_0"], obs2["ship_0"])
    assert w.x[0].tolist() == [175, 175, 250]


def test_seed_drives_only_the_random_movers():
    def trajectory(seed):
        env = marine_pz.parallel_env(scenario=SCENARIO)
        env.reset(seed=seed)
        xs = []
        for _ in range(35):  # the agent meets the constant mover head-on at about step 40
            env.step({"ship_0": 0})
            xs.append(env.world.x[0].copy())
        return np.array(xs)

    a, b = trajectory(1), trajectory(2)
    np.testing.assert_array_equal(a[:, :2], b[:, :2])  # agent and constant mover: the same
    assert not np.array_equal(a[:, 2], b[:, 2])  # the random mover: a different rudder history


def test_scenario_fixes_counts_and_size():
    env = marine_pz.parallel_env(scenario=SCENARIO, horizon=100.0, colregs=False)
    assert env.config.world.n_movers == 2 and env.config.grid.horizon == 100.0
    with pytest.raises(ValueError, match="n_movers"):
        marine_pz.parallel_env(scenario=SCENARIO, n_movers=3)
    with pytest.raises(ValueError, match="speed"):
        marine_pz.parallel_env(scenario=SCENARIO, speed_max=2.0)  # the agent's 3 m/s is now out of bounds


def test_mover_behaviours_come_from_the_scenario_and_a_contradiction_is_an_error():
    # SCENARIO's movers are "constant" and "random": a mover_behavior field cannot override either.
    for behavior in ("constant", "random"):
        with pytest.raises(ValueError, match="mover_behavior"):
            marine_pz.parallel_env(scenario=SCENARIO, mover_behavior=behavior)
    same = {"ships": [s for s in SCENARIO["ships"] if s.get("behavior") != "random"]}
    env = marine_pz.parallel_env(scenario=same, mover_behavior="constant")  # agrees with every mover: fine
    assert env.world.n_movers == 1


def test_a_base_config_gives_way_to_the_scenario_counts_and_keeps_the_rest():
    from marine_pz.core.config import EnvConfig

    base = EnvConfig.from_flat(n_agents=4, n_movers=0, n_static=3, arena_size=500.0, horizon=150.0)
    env = marine_pz.parallel_env(scenario=SCENARIO, config=base)
    world = env.config.world
    assert (world.n_agents, world.n_movers, world.n_static, world.arena_size) == (1, 2, 1, 350.0)
    assert env.config.grid.horizon == 150.0  # the rest of the base config applies
    with pytest.raises(ValueError, match="n_agents"):  # a flat field still may not contradict the scenario
        marine_pz.parallel_env(scenario=SCENARIO, config=base, n_agents=4)


def test_a_loaded_scenario_is_checked_again_against_the_env_config():
    sc = load_scenario(SCENARIO)  # valid for the default 13 m hitbox; the two movers are 125 m apart
    with pytest.raises(ValueError, match=r"ship 2: fields 'x', 'y' start inside the hitbox \(130.0 m\) of ship 1"):
        marine_pz.parallel_env(scenario=sc, hitbox_radius=130.0)
    with pytest.raises(ValueError, match="speed"):
        marine_pz.parallel_env(scenario=sc, speed_max=2.0)
