"""The scenario suite: every file loads and validates, runs in the env, and shows its named COLREG class."""

from __future__ import annotations

import json

import numpy as np
import pytest

import marine_pz
from marine_pz.scenarios import SCENARIO_DIR, list_scenarios, scenario_path
from marine_pz.world.scenario import load_scenario

NAMED = {
    "head_on": "head_on",
    "crossing_give_way": "give_way",
    "crossing_stand_on": "stand_on",
    "overtaking": "overtaking",
}
MULTI = ("multi_three_ships", "multi_dense")


def test_the_suite_has_the_required_scenarios():
    assert set(NAMED) | set(MULTI) <= set(list_scenarios())
    assert list_scenarios() == sorted(p.stem for p in SCENARIO_DIR.glob("*.json"))


def test_scenario_path_rejects_unknown_names():
    assert scenario_path("head_on") == scenario_path("head_on.json") == SCENARIO_DIR / "head_on.json"
    with pytest.raises(ValueError, match=r"unknown scenario 'nope'.*head_on"):
        scenario_path("nope")


@pytest.mark.parametrize("name", list_scenarios())
def test_scenario_loads_and_validates(name):
    path = scenario_path(name)
    sc = load_scenario(path)
    assert sc.source == json.loads(path.read_text())
    assert sc.size == 350.0 and sc.n_agents >= 1
    assert all(b == "constant" for b in sc.mover_behavior)  # reproducible encounters


@pytest.mark.parametrize("name", list_scenarios())
def test_scenario_runs_in_the_env(name):
    env = marine_pz.parallel_env(scenario=scenario_path(name))
    obs, infos = env.reset(seed=0)
    sc = load_scenario(scenario_path(name))
    assert sorted(obs) == [f"ship_{i}" for i in range(sc.n_agents)]
    np.testing.assert_allclose([infos["ship_0"]["x"], infos["ship_0"]["y"]], sc.agent_state[0, :2])
    for _ in range(5):
        obs, rewards, terms, truncs, _ = env.step({a: 0 for a in env.agents})
        assert all(np.isfinite(o).all() for o in obs.values())
        assert not any(terms.values()) and not any(truncs.values()) and set(rewards) == set(obs)
    env.close()


@pytest.mark.parametrize("name", MULTI)
def test_multi_ship_scenarios_have_three_or_more_ships(name):
    sc = load_scenario(scenario_path(name))
    assert sc.n_agents + sc.n_movers >= 3


def test_dense_scenario_has_static_obstacles_and_several_agents():
    sc = load_scenario(scenario_path("multi_dense"))
    assert sc.n_agents >= 2 and sc.n_movers >= 2 and sc.n_static >= 1


@pytest.mark.parametrize(("name", "expected"), NAMED.items())
def test_two_ship_scenarios_show_their_class(name, expected):
    """ship_0 keeps its course until the mover enters the horizon; its first non-None class is the named one."""
    env = marine_pz.parallel_env(scenario=scenario_path(name))
    _, infos = env.reset(seed=0)
    seen = None
    for _ in range(40):
        classes = {k: v for k, v in infos["ship_0"]["colregs"].items() if v is not None}
        if classes:
            seen = classes
            break
        _, _, _, _, infos = env.step({a: 0 for a in env.agents})
    assert seen == {"mover_0": expected}
    env.close()
