"""The shield at the environments' door (SPEC §11): the masks in the infos, the dict observation, the Gymnasium
env's ``action_masks()``, through PettingZoo's and Gymnasium's checkers."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import marine_pz

WORLD = {"n_agents": 4, "n_movers": 0, "n_static": 3}


def play(env, seed: int, rng: np.random.Generator):
    obs, infos = env.reset(seed=seed)
    yield None, obs, infos
    while env.agents:
        actions = {a: int(rng.integers(5)) for a in env.agents}
        out = env.step(actions)
        yield actions, out[0], out[4]


@pytest.mark.parametrize("mode", ["mask", "enforce"])
def test_every_live_agent_has_a_mask_and_every_acting_agent_a_shield_entry(mode):
    env = marine_pz.parallel_env(**WORLD, shield=mode)
    rng = np.random.default_rng(0)
    restricted = overridden = 0
    for seed in range(4):
        for actions, _, infos in play(env, seed, rng):
            for agent in env.agents:
                mask = infos[agent]["action_mask"]
                assert mask.dtype == np.int8 and mask.shape == (5,) and mask.any()
                restricted += not mask.all()
            if actions is None:
                assert all("shield" not in i for i in infos.values())
                continue
            for agent in actions:
                entry = infos[agent]["shield"]
                assert set(entry) == {"overridden", "outside_mask", "emergency", "duties"}
                overridden += entry["overridden"]
                assert entry["overridden"] == (mode == "enforce" and entry["outside_mask"])
                for duty in entry["duties"]:
                    assert duty["duty"] in ("hold", "no_port", "give_way") and duty["other"] != agent
                if agent not in env.agents:  # it has just finished: no mask for an action it will not take
                    assert "action_mask" not in infos[agent]
            assert all("colreg_violations" not in i for i in infos.values())  # no penalty: no judge keys
    assert restricted > 0 and (overridden > 0) == (mode == "enforce")


def test_no_shield_keys_without_a_shield():
    env = marine_pz.parallel_env(**WORLD)
    for _, _, infos in play(env, 0, np.random.default_rng(1)):
        assert all("action_mask" not in i and "shield" not in i for i in infos.values())


def test_the_dict_observation_passes_pettingzoos_checkers_and_carries_the_mask():
    env = marine_pz.parallel_env(**WORLD, shield="mask", mask_observations=True)
    parallel_api_test(env, num_cycles=300)
    parallel_seed_test(lambda: marine_pz.parallel_env(**WORLD, shield="mask", mask_observations=True))
    api_test(marine_pz.env(**WORLD, shield="enforce", mask_observations=True), num_cycles=200)
    assert set(env.observation_space("ship_0").spaces) == {"observations", "action_mask"}
    for _, obs, infos in play(env, 3, np.random.default_rng(2)):
        for agent in obs:
            expected = infos[agent].get("action_mask", np.ones(5, np.int8))
            np.testing.assert_array_equal(obs[agent]["action_mask"], expected)
            assert obs[agent]["observations"].shape == (208,)


def test_the_gymnasium_env_offers_action_masks_and_the_dict_observation():
    env = gymnasium.make(marine_pz.SINGLE_SHIP_ID, shield="enforce", frame_stack=4, mask_observations=True)
    check_env(env.unwrapped)
    plain = gymnasium.make(marine_pz.SINGLE_SHIP_ID, shield="mask", n_movers=5, n_static=3)
    check_env(plain.unwrapped)
    rng, restricted = np.random.default_rng(4), 0
    _, info = plain.reset(seed=5)
    for _ in range(600):
        masks = plain.unwrapped.action_masks()
        assert masks.dtype == bool and masks.shape == (5,)
        np.testing.assert_array_equal(masks, info["action_mask"].astype(bool))
        restricted += not masks.all()
        _, _, term, trunc, info = plain.step(int(rng.integers(5)))
        if term or trunc:
            assert plain.unwrapped.action_masks().all()  # no mask after the end: every action
            _, info = plain.reset()
    assert restricted > 0
    off = gymnasium.make(marine_pz.SINGLE_SHIP_ID)
    off.reset(seed=0)
    assert off.unwrapped.action_masks().all()


def test_bad_adapter_arguments_are_refused():
    with pytest.raises(ValueError, match="mask_observations"):
        marine_pz.parallel_env(mask_observations="yes")
    with pytest.raises(ValueError, match="shield must be one of"):
        gymnasium.make(marine_pz.SINGLE_SHIP_ID, shield="on")
