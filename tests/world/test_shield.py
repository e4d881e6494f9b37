"""The Rules' shield in the batched world (SPEC §11): masks that admit exactly the actions the judge would not
punish, never an empty mask, the emergency rule, the modes, and random actions kept to their duties."""

from __future__ import annotations

import numpy as np
import pytest

from marine_pz.core.config import EnvConfig
from marine_pz.core.dynamics import dynamics_constants
from marine_pz.eval import RandomController, judge_records, run_episodes, shield_summary
from marine_pz.eval.protocol import SHIELDED_DUTIES
from marine_pz.rules import judge_tracks
from marine_pz.rules.duties import HOLD
from marine_pz.rules.encounters import constants
from marine_pz.world import World, load_scenario
from marine_pz.world.shield import shield_constants, shield_masks

SHIELDED = set(SHIELDED_DUTIES)
EXACT = {"shield_course_margin": 0.0, "shield_speed_margin": 0.0}
"""No margins: the masks are then the judge's own bounds."""


def scenario_world(own: dict, other: dict, **fields) -> World:
    sc = {"size": 350.0, "ships": [{"role": "agent", "goal": [175.0, 340.0], **own},
                                   {"role": "mover", "behavior": "constant", **other}]}  # fmt: skip
    config = EnvConfig.from_flat(n_agents=1, n_movers=1, n_static=0, **{"shield": "mask", **EXACT, **fields})
    scenario = load_scenario(sc, config)
    world = World(EnvConfig.from_flat(config, **scenario.config_fields()), 1, rng=np.random.default_rng(0),
                  scenario=scenario)  # fmt: skip
    world.reset()
    return world


def branch(world: World, first: int, steps: int = 60) -> set[str]:
    """Play ``first`` from the world's state, then centre the helm one rudder step per step and keep: the shield's
    prediction of ``first``, played out; returns the violations of the shielded duties the judge finds."""
    copy = World(world.config, 1, rng=np.random.default_rng(0), scenario=world.scenario)
    copy.set_state(world.get_state())
    rows = [np.stack([copy.x[0], copy.y[0], copy.heading[0], copy.speed[0]], -1)]
    action = first
    for _ in range(steps):
        copy.step(np.array([[action]]))
        rows.append(np.stack([copy.x[0], copy.y[0], copy.heading[0], copy.speed[0]], -1))
        if not copy.alive[0, 0]:
            break
        rudder = copy.rudder[0, 0]
        action = 3 if rudder > 0 else 4 if rudder < 0 else 0
    tracks = np.array(rows)
    records = judge_tracks({"ship_0": tracks[:, 0], "mover_0": tracks[:, 1]}, judged=["ship_0"], size=350.0)
    assert records, "the branch must produce the encounter the duty anticipates"
    return set().union(*(r.violations for r in records)) & SHIELDED


NORTH_RIGHT = {"x": 175, "y": 100, "heading": 0, "speed": 3, "rudder": 15}
"""Ship 0 northbound at 3 m/s, turning to starboard at 15° of rudder; ``NORTH_LEFT`` to port."""
NORTH_LEFT = {**NORTH_RIGHT, "rudder": -15}
FROM_PORT = {"x": 105, "y": 170, "heading": 90, "speed": 3}
"""A mover from ship 0's port bow on a collision course: ship 0 stands on (hold, and no turn to port)."""
CASES = {
    # Being overtaken (hold): ship 0 slow and turning to starboard, mover 0 coming up slowly from astern (the
    # give-way ship is not plainly failing for 10 s: no release before the course checks).
    "overtaken_hold": ({**NORTH_RIGHT, "speed": 1.5}, {"x": 175, "y": 60, "heading": 0, "speed": 3}, "hold"),
    # Head-on (no port turn): ship 0 turning to port, mover 0 ahead on a reciprocal course.
    "head_on_no_port": (NORTH_LEFT, {"x": 175, "y": 200, "heading": 180, "speed": 3}, "no_port"),
    "crossing_hold": (NORTH_RIGHT, FROM_PORT, "hold"),
    "crossing_no_port": (NORTH_LEFT, FROM_PORT, "no_port"),
}


@pytest.mark.parametrize(("own", "other", "duty"), CASES.values(), ids=CASES)
def test_the_mask_admits_exactly_the_actions_the_judge_does_not_punish(own, other, duty):
    world = scenario_world(own, other)
    assert duty in {d for _, d, _, _ in world.shield_duties(0, 0, executed=False)}
    mask = world.action_mask[0, 0]
    punished = [bool(branch(world, a)) for a in range(5)]
    assert mask.tolist() == [not p for p in punished]
    assert mask.any() and not mask.all()  # the scenario restricts: some actions admitted, some not


def test_a_mask_is_never_empty_where_duties_conflict():
    # Ship 0 holds toward ships 1 and 2 with courses 18° apart and a band of ±8° each: no action keeps both. The
    # mask is then the actions of least predicted excess: keeping its heading, between the two courses (a speed
    # change adds a speed excess; a rudder step, a larger course excess toward one of them).
    config = EnvConfig.from_flat(n_agents=3, n_movers=0, n_static=0, shield="enforce")
    dyn, jp, sp = dynamics_constants(config.dynamics), constants(config.judge), shield_constants(config)
    x, y = np.array([[175.0, 60.0, 290.0]]), np.array([[175.0, 60.0, 60.0]])
    heading, speed, zeros = np.zeros((1, 3)), np.full((1, 3), 3.0), np.zeros((1, 3))
    kind = np.array([[[0, HOLD, HOLD]]], np.int8)
    psi = np.array([[[0.0, 9.0, -9.0]]])
    mask, emergency, best = np.empty((1, 1, 5), bool), np.empty((1, 1), bool), np.empty((1, 1), np.int64)
    ship = np.array([0])  # ship 0 is own ship 0
    shield_masks(10, x, y, heading, speed, zeros, zeros, np.ones((1, 3), bool), ship, ship, zeros[:, :0],
                 zeros[:, :0], dyn, jp, sp, kind, np.zeros((1, 1, 3), np.int64), psi, np.full((1, 1, 3), 3.0), mask,
                 emergency, best)  # fmt: skip
    assert mask[0, 0].tolist() == [True, False, False, False, False]
    assert best[0, 0] == 0 and not emergency[0, 0]


def test_a_held_course_into_a_wall_lifts_the_mask_and_counts_the_emergency():
    # Ship 0, 12 m short of the north wall at 1.5 m/s, is being overtaken: its hold admits no change of speed, and
    # every course it may keep reaches the wall within the 10 s horizon. Only slowing to 1 m/s stops short of it.
    own = {"x": 175, "y": 338, "heading": 0, "speed": 1.5, "goal": [175.0, 200.0]}
    margins = {"shield_course_margin": 2.0, "shield_speed_margin": 0.1}  # the defaults: a hold's band of ±0.4 m/s
    world = scenario_world(own, {"x": 175, "y": 300, "heading": 0, "speed": 2.5}, **margins)
    assert world._emergency[0, 0]
    assert world.action_mask[0, 0].tolist() == [False, False, True, False, False]
    result = world.step(np.array([[0]]))
    assert result.emergency[0, 0] and result.outside_mask[0, 0] and not result.overridden[0, 0]  # mode mask
    # Without the emergency rule, the hold's mask stands (it never lifts).
    still = scenario_world(own, {"x": 175, "y": 300, "heading": 0, "speed": 2.5}, shield_emergency_horizon=0, **margins)
    assert not still._emergency[0, 0] and not still.action_mask[0, 0, 2]


def test_enforce_replaces_an_action_outside_the_mask_by_the_shields_own():
    world = scenario_world(NORTH_RIGHT, FROM_PORT, shield="enforce")
    mask = world.action_mask[0, 0].copy()
    wrong = int(np.flatnonzero(~mask)[0])
    best = int(world._best[0, 0])
    assert mask[best]
    reference = World(world.config, 1, rng=np.random.default_rng(0), scenario=world.scenario)
    reference.set_state(world.get_state())
    result = world.step(np.array([[wrong]]))
    assert result.overridden[0, 0] and result.outside_mask[0, 0]
    reference.step(np.array([[best]]))  # the shield's own action, given directly
    assert world.heading[0, 0] == reference.heading[0, 0] and world.rudder[0, 0] == reference.rudder[0, 0]


def test_random_actions_under_enforce_keep_their_hold_and_no_port_duties():
    # The property of SPEC §11: outside emergency steps, no hold or no-port duty broken (at most 1 % of the
    # stand-on and head-on encounters), over many seeded episodes of four ships and three static obstacles.
    config = EnvConfig.from_flat(n_agents=4, n_movers=0, n_static=3, shield="enforce")
    records = run_episodes(config, RandomController(5), 150, seed=11, record=True)
    figures = shield_summary(records, judge_records(records, config))
    assert figures["held_encounters"] >= 80
    assert figures["duties_broken"] <= 0.01 * figures["held_encounters"]
    assert figures["overridden_share"] > 0  # random actions do break duties, which the shield overrides
    # The same episodes without the shield break them often.
    off = EnvConfig.from_flat(n_agents=4, n_movers=0, n_static=3)
    encounters = judge_records(run_episodes(off, RandomController(5), 150, seed=11, record=True), off)
    held = [e for e in encounters if e.role in ("stand_on", "head_on")]
    assert sum(bool(set(e.violations) & SHIELDED) for e in held) > 0.3 * len(held)


def test_the_shield_runs_the_judge_without_a_colreg_penalty_and_its_state_round_trips():
    config = EnvConfig.from_flat(n_agents=4, n_movers=0, n_static=3, shield="mask")
    world = World(config, 4, rng=np.random.default_rng(2), auto_reset="env")
    world.reset()
    rng = np.random.default_rng(3)
    for _ in range(40):
        result = world.step(rng.integers(0, 5, (4, 4)))
        assert result.colreg_violations is None  # no penalty: no reward shaping, the judge runs for the shield
    assert world.judge is not None and world.action_mask.shape == (4, 4, 5)
    copy = World(config, 4, rng=np.random.default_rng(9), auto_reset="env")
    copy.set_state(world.get_state())
    np.testing.assert_array_equal(copy.action_mask, world.action_mask)
    actions = rng.integers(0, 5, (4, 4))
    a, b = world.step(actions), copy.step(actions)
    np.testing.assert_array_equal(a.outside_mask, b.outside_mask)
    np.testing.assert_array_equal(copy.action_mask, world.action_mask)


def test_policy_movers_are_shielded_too():
    from marine_pz.rl import PolicyMovers

    movers = PolicyMovers("checkpoints/shared_policy.pt")
    config = EnvConfig.from_flat(n_agents=2, n_movers=2, n_static=1, mover_behavior="policy", shield="enforce")
    world = World(config, 8, rng=np.random.default_rng(4), traffic=movers)
    world.reset()
    assert world.mover_action_mask.shape == (8, 2, 5) and world.judge.shape == (8, 4, 4)  # every ship an own ship
    rng = np.random.default_rng(5)
    restricted = False
    for _ in range(150):
        world.step(rng.integers(0, 5, (8, 2)))
        restricted |= not world.mover_action_mask.all()
        if not world.alive.any():
            break
    assert restricted


def test_bad_shield_fields_are_refused_by_name():
    with pytest.raises(ValueError, match="shield must be one of"):
        EnvConfig.from_flat(shield="on")
    with pytest.raises(ValueError, match="shield_course_margin"):
        EnvConfig.from_flat(shield_course_margin=-1.0)
    with pytest.raises(ValueError, match="shield_speed_margin"):
        EnvConfig.from_flat(shield_speed_margin=0.5)  # the whole speed tolerance: no band left
    with pytest.raises(ValueError, match="shield_emergency_horizon"):
        EnvConfig.from_flat(shield_emergency_horizon=2.5)
