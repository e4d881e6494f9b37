"""COLREG compliance on hand-built trajectories: one compliant and one violating case per class.

Every case is two ships on straight lines (or with one simple turn) at 1 s steps; the COLREG classes are the
real ones, computed with :func:`marine_pz.core.colregs.classify_batch`, and each test asserts that the
class at the encounter's start is the one it is named after. The numbers in the comments were worked out on
paper (relative motion of two straight courses).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marine_pz.core import colregs
from marine_pz.core.config import EnvConfig
from marine_pz.core.encounters import JUDGED, VIOLATION, EncounterTracker
from marine_pz.core.scenario import load_scenario
from marine_pz.core.world import OUTCOME_NAMES, World
from marine_pz.envs.parallel import make_world_config
from marine_pz.eval import GoalSeeker, run_episodes
from marine_pz.eval.colregs_compliance import (
    ComplianceConfig,
    Encounter,
    judge_encounters,
    judge_records,
    summarize_compliance,
    track_records,
)
from marine_pz.scenarios import scenario_path

CONFIG = EnvConfig()
T = 90


def path(x0: float, y0: float, headings, speed) -> np.ndarray:
    """(T, 4) states of a ship that, at each step, first takes the heading then moves along it at the speed
    (one for every step, or one of each step) (as the world)."""
    headings = np.asarray(headings, dtype=np.float64) % 360.0
    speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), headings.shape)
    out = np.zeros((len(headings), 4))
    out[0] = x0, y0, headings[0], speeds[0]
    for t in range(1, len(headings)):
        h, v = math.radians(headings[t]), speeds[t]
        out[t] = out[t - 1, 0] + v * math.sin(h), out[t - 1, 1] + v * math.cos(h), headings[t], v
    return out


def straight(x0: float, y0: float, heading: float, speed: float, steps: int = T) -> np.ndarray:
    return path(x0, y0, np.full(steps, float(heading)), speed)


def turning(x0: float, y0: float, heading: float, speed: float, start: int, rate: float, total: float) -> np.ndarray:
    """Straight, then from step ``start`` a turn at ``rate`` deg/step until the heading changed by ``total``."""
    change = np.clip((np.arange(T) - start + 1) * rate, min(0.0, total), max(0.0, total))
    return path(x0, y0, heading + np.where(np.arange(T) >= start, change, 0.0), speed)


def records(ships: list[np.ndarray], n_agents: int = 1, alive: np.ndarray | None = None):
    """The per-step lists of one environment, with real COLREG classes.

    Args:
        ships: (T, 4) states of each moving ship, agents first.
        n_agents: how many of them are agents.
        alive: (T, A) live agents; all alive if None.
    """
    states = np.stack(ships, axis=1)  # (T, N, 4)
    steps, N, _ = states.shape
    A = n_agents
    alive = np.ones((steps, A), dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
    traj, live, classes = [], [], []
    for t in range(steps):
        s = states[t]
        present = np.ones(N, dtype=bool)
        present[:A] = alive[t]
        dx = s[None, :, 0] - s[:A, None, 0]
        dy = s[None, :, 1] - s[:A, None, 1]
        codes = colregs.classify_batch(
            dx, dy, s[:A, None, 2], s[:A, None, 3], s[None, :, 2], s[None, :, 3], CONFIG.colreg, CONFIG.grid.horizon
        )
        visible = present[:A, None] & present[None, :] & ~np.eye(A, N, dtype=bool)
        traj.append(s[None].copy())
        live.append(alive[t][None].copy())
        classes.append(np.where(visible, codes, colregs.NONE).astype(np.int8)[None])
    return traj, live, classes


def judge(ships, n_agents=1, alive=None, **kw) -> list[Encounter]:
    traj, live, classes = records(ships, n_agents, alive)
    return judge_encounters(traj, live, classes, n_agents, CONFIG, **kw)


def only(encounters: list[Encounter], cls: str) -> Encounter:
    """The single encounter, asserting its class at the start."""
    assert len(encounters) == 1, encounters
    (e,) = encounters
    assert e.colreg_class == cls
    assert e.start_distance <= CONFIG.grid.horizon
    return e


# ---------------------------------------------------------------- head-on (Rule 14)
def test_head_on_port_to_port_is_compliant():
    own = straight(0, 0, 0, 3)
    other = straight(-30, 200, 180, 3)  # 30 m to port of the own track: CPA 30 m at t = 33, abeam to port
    e = only(judge([own, other]), "head_on")
    assert e.side_at_cpa == "port" and e.bearing_at_cpa == pytest.approx(-90, abs=6)
    assert e.cpa_step in (33, 34) and e.cpa_distance == pytest.approx(30, abs=1)
    assert e.compliant is True


def test_head_on_starboard_to_starboard_violates():
    e = only(judge([straight(0, 0, 0, 3), straight(30, 200, 180, 3)]), "head_on")
    assert e.side_at_cpa == "starboard" and e.bearing_at_cpa == pytest.approx(90, abs=6)
    assert e.compliant is False


def test_side_at_start_is_the_bearing_of_the_first_step():
    # The other ship 30 m to port (resp. starboard) of the own track, 200 m ahead: the encounter starts at the
    # first step within the 120 m horizon, the other still on that side, bearing atan2(∓30, ~116).
    port = only(judge([straight(0, 0, 0, 3), straight(-30, 200, 180, 3)]), "head_on")
    starboard = only(judge([straight(0, 0, 0, 3), straight(30, 200, 180, 3)]), "head_on")
    for e, sign in ((port, -1), (starboard, 1)):
        gap = 200 - 6 * e.start_step  # along-track distance at the start (both at 3 m/s)
        assert e.bearing_at_start == pytest.approx(sign * math.degrees(math.atan2(30, gap)), abs=1e-9)
    assert (port.side_at_start, port.compliant) == ("port", True)
    assert (starboard.side_at_start, starboard.compliant) == ("starboard", False)
    split = summarize_compliance([port, starboard])["head_on_by_side_at_start"]
    assert split == {"port": {"compliance": 100.0, "encounters": 1}, "starboard": {"compliance": 0.0, "encounters": 1}}


def test_head_on_turn_to_starboard_passes_port_to_port():
    # Dead ahead on reciprocal courses; the own ship alters 30° to starboard once the encounter started.
    own = turning(0, 0, 0, 3, start=25, rate=5, total=30)
    other = straight(0, 230, 180, 3)  # within the horizon from t = 19
    e = only(judge([own, other]), "head_on")
    assert e.start_step < 25
    assert e.side_at_cpa == "port" and e.compliant is True
    assert e.heading_change == pytest.approx(30)


# ---------------------------------------------------------------- give-way (Rules 15-16)
# The own ship heads north from the origin; the other comes from (100, 100) heading west at 3 m/s, so both
# straight courses meet at (0, 100): the other is on the own starboard bow (45°) and the own ship gives way.
def crossing(own_speed: float) -> list[np.ndarray]:
    return [straight(0, 0, 0, own_speed), straight(100, 100, 270, 3)]


def test_give_way_passing_astern_is_compliant():
    # At 1.5 m/s the own ship reaches the crossing at t = 67, long after the other (t = 33): astern.
    # CPA: relative (100 - 3t, 100 - 1.5t), closest at t = 40, 44.7 m.
    e = only(judge(crossing(1.5)), "give_way")
    assert not e.crossed_ahead and e.crossed_astern
    assert e.cpa_distance == pytest.approx(44.7, abs=0.5)
    assert e.compliant is True


def test_give_way_crossing_ahead_violates():
    # At 5 m/s the own ship crosses y = 100 at t = 20, 40 m ahead of the other's bow; CPA 34 m (> safe).
    e = only(judge(crossing(5.0)), "give_way")
    assert e.crossed_ahead and not e.crossed_astern
    assert e.cpa_distance == pytest.approx(34.3, abs=0.5)
    assert e.cpa_distance >= 2 * CONFIG.world.hitbox_radius
    assert e.compliant is False


def test_give_way_astern_but_too_close_violates():
    # At 2.3 m/s the own ship passes astern (crossing at t = 43.5, the other 30 m beyond) but CPA is 18.5 m.
    e = only(judge(crossing(2.3)), "give_way")
    assert not e.crossed_ahead and e.crossed_astern
    assert e.cpa_distance == pytest.approx(18.5, abs=0.5)
    assert CONFIG.world.hitbox_radius < e.cpa_distance < 2 * CONFIG.world.hitbox_radius
    assert e.compliant is False
    # With a smaller safe distance the same encounter complies.
    assert only(judge(crossing(2.3), safe_distance=15.0), "give_way").compliant is True


def test_give_way_turn_to_starboard_passes_astern():
    # Same crossing at 3 m/s (collision course); the own ship turns 90° to starboard and runs parallel to
    # the other's reciprocal, then never crosses ahead of it.
    own = turning(0, 0, 0, 3, start=10, rate=10, total=90)
    e = only(judge([own, straight(100, 100, 270, 3)]), "give_way")
    assert e.start_step < 10
    assert not e.crossed_ahead
    assert e.cpa_distance >= 2 * CONFIG.world.hitbox_radius
    assert e.compliant is True


def legs(x0: float, y0: float, parts: list[tuple[float, float, int]]) -> np.ndarray:
    """(T, 4) states of a ship sailing straight legs: ``(heading, speed, steps)`` each, from ``(x0, y0)``."""
    headings, speeds, steps = zip(*parts, strict=True)
    return path(x0, y0, np.repeat(headings, steps), np.repeat(speeds, steps))


def online_verdicts(ships: list[np.ndarray]) -> list[int]:
    """The verdicts the reward's tracker (``verdict_at_cpa``) gives one agent's encounters with one ship."""
    traj, live, classes = records(ships)
    tracker = EncounterTracker(1, 1, 2, horizon=CONFIG.grid.horizon, jump=175.0, safe_distance=26.0,
                               verdict_at_cpa=True)  # fmt: skip
    return track_records(tracker, traj, live, classes).verdict.tolist()


def passed_astern_then_across_the_bow() -> list[np.ndarray]:
    # The other, 40 m east and 100 m north, heads west at 1 m/s; the own ship heads north at 1 m/s and
    # gives way: it passes astern, CPA 42 m at t = 71 (relative (40 - t, 100 - t)). Then it runs
    # south-west at 5 m/s for 20 s and north-west for 25 s, and crosses the other's course line 60 m ahead
    # of its bow at t = 110, the two never closer than at the CPA.
    own = legs(0, 0, [(0, 1.0, 71), (240, 5.0, 20), (330, 5.0, 25)])
    return [own, straight(40, 100, 270, 1.0, steps=len(own))]


def test_give_way_crossing_ahead_after_cpa_is_not_counted():
    # The encounter ends at its CPA (the definition): a crossing ahead after it, ships opening, is
    # not the give-way ship crossing ahead of the stand-on ship.
    e = only(judge(passed_astern_then_across_the_bow()), "give_way")
    assert e.cpa_step == 71 and e.cpa_distance == pytest.approx(42.0, abs=0.5)
    assert e.crossed_ahead and not e.crossed_ahead_by_cpa  # the crossing happened, after the CPA
    assert e.compliant is True


def test_the_reward_does_not_penalise_a_crossing_ahead_after_cpa():
    assert online_verdicts(passed_astern_then_across_the_bow()) == [JUDGED]  # once, at its CPA, compliant


def test_the_reward_penalises_a_crossing_ahead_that_a_closer_approach_follows():
    # The same, but after crossing ahead the own ship turns east, back towards the other, and passes it
    # 32.6 m off at t = 141, closer than at t = 71: the CPA is now after the crossing, which counts.
    own = legs(0, 0, [(0, 1.0, 71), (240, 5.0, 20), (330, 5.0, 26), (90, 2.0, 40)])
    ships = [own, straight(40, 100, 270, 1.0, steps=len(own))]
    e = only(judge(ships), "give_way")
    assert e.cpa_step == 141 and e.cpa_distance == pytest.approx(32.6, abs=0.1)  # >= the safe distance
    assert e.crossed_ahead_by_cpa and e.compliant is False
    assert online_verdicts(ships) == [JUDGED, VIOLATION]


# ---------------------------------------------------------------- overtaking (Rule 13)
def test_overtaking_with_safe_cpa_is_compliant():
    # Own at 4 m/s comes up from astern on a ship 60 m ahead at 2 m/s, 30 m abeam: CPA 30 m at t = 30.
    e = only(judge([straight(0, 0, 0, 4), straight(30, 60, 0, 2)]), "overtaking")
    assert e.start_step == 0 and e.cpa_distance == pytest.approx(30, abs=0.1)
    assert e.compliant is True


def test_overtaking_too_close_violates():
    e = only(judge([straight(0, 0, 0, 4), straight(15, 60, 0, 2)]), "overtaking")
    assert e.cpa_distance == pytest.approx(15, abs=0.1)
    assert e.compliant is False
    assert only(judge([straight(0, 0, 0, 4), straight(15, 60, 0, 2)], safe_distance=14), "overtaking").compliant


# ---------------------------------------------------------------- stand-on (Rule 17)
# The other comes from (-100, 100) heading east at 2 m/s: on the own port bow, crossing ahead -> stand-on.
def test_stand_on_keeping_course():
    e = only(judge([straight(0, 0, 0, 3), straight(-100, 100, 90, 2)]), "stand_on")
    assert e.heading_change == 0 and e.kept_course
    assert e.compliant is None


def test_stand_on_turning_is_reported_not_judged():
    own = turning(0, 0, 0, 3, start=10, rate=-5, total=-30)  # a 30° turn to port before CPA
    encounters = judge([own, straight(-100, 100, 90, 2)])
    e = only(encounters, "stand_on")
    assert e.start_step < 10 < e.cpa_step
    assert e.heading_change == pytest.approx(30) and not e.kept_course
    assert e.compliant is None
    summary = summarize_compliance(encounters)
    assert summary["colreg_compliance"] is None  # not in the overall figure
    assert summary["compliance_by_class"]["stand_on"] == 0.0
    assert summary["encounters"] == {"head_on": 0, "give_way": 0, "overtaking": 0, "stand_on": 1, "total": 1}


def test_stand_on_threshold_is_configurable():
    own = turning(0, 0, 0, 3, start=10, rate=-5, total=-30)
    e = only(
        judge([own, straight(-100, 100, 90, 2)], compliance=ComplianceConfig(stand_on_heading_change=45)), "stand_on"
    )
    assert e.kept_course


# ---------------------------------------------------------------- encounter bookkeeping
def test_agents_judge_each_other_from_both_sides():
    # Two agents head-on, port to port: each sees the other on its port side.
    encounters = judge([straight(0, 0, 0, 3), straight(-30, 200, 180, 3)], n_agents=2)
    assert sorted((e.agent, e.other, e.other_is_agent) for e in encounters) == [(0, 1, True), (1, 0, True)]
    assert all(e.colreg_class == "head_on" and e.compliant for e in encounters)


def test_a_finished_ship_ends_the_encounter_at_its_last_step():
    # The other agent's episode ends at step 25 (alive until 24): its position at 25 is the last one seen.
    alive = np.ones((T, 2), dtype=bool)
    alive[25:, 1] = False
    encounters = judge([straight(0, 0, 0, 3), straight(-30, 200, 180, 3)], n_agents=2, alive=alive)
    e = next(e for e in encounters if e.agent == 0)
    assert e.end_step == e.cpa_step == 25
    assert e.cpa_distance > 30


def test_a_new_encounter_after_a_wrap():
    # The other passes, then jumps back ahead (a mover wrapping round the arena) and comes on again.
    own = straight(0, 0, 0, 1)
    other = straight(-30, 150, 180, 3)
    other[60:] = straight(-30, 200 + 60, 180, 3, T - 60)
    encounters = judge([own, other])
    assert [e.colreg_class for e in encounters] == ["head_on", "head_on"]
    assert encounters[0].end_step == 59 and encounters[1].start_step >= 60


def test_separated_ships_end_the_encounter_and_may_meet_again():
    # A head-on pass; the other runs on beyond the horizon, turns round and comes up from astern, faster:
    # a second encounter, in which the own ship is being overtaken (stand-on).
    steps = 150
    own = straight(0, 0, 0, 1, steps)
    other = path(-30, 150, np.where(np.arange(steps) < 60, 180.0, 0.0), 5)
    first, second = judge([own, other])
    assert (first.colreg_class, first.compliant) == ("head_on", True)
    assert first.cpa_distance == pytest.approx(30) and first.end_step < 60
    assert second.colreg_class == "stand_on" and second.start_step > 60
    assert second.cpa_distance == pytest.approx(30)


def test_batched_environments_match_single_ones():
    cases = [crossing(5.0), crossing(1.5), [straight(0, 0, 0, 4), straight(15, 60, 0, 2)]]
    parts = [records(c) for c in cases]
    traj, live, classes = ([np.concatenate([p[k][t] for p in parts]) for t in range(T)] for k in range(3))
    batched = judge_encounters(traj, live, classes, 1, CONFIG)
    assert traj[0].shape == (3, 2, 4) and len(batched) == 3
    for env, case in enumerate(cases):
        (single,) = judge(case)
        (mine,) = [e for e in batched if e.env == env]
        assert mine == Encounter(**{**single.__dict__, "env": env})


def test_no_encounter_beyond_the_horizon():
    assert judge([straight(0, 0, 0, 3), straight(-150, 200, 180, 3)]) == []


def test_input_validation():
    traj, live, classes = records([straight(0, 0, 0, 3), straight(-30, 200, 180, 3)])
    with pytest.raises(ValueError, match="one length"):
        judge_encounters(traj, live[:-1], classes, 1)
    with pytest.raises(ValueError, match="n_agents"):
        judge_encounters(traj, live, classes, 3)
    with pytest.raises(ValueError, match=r"alive\[0\]"):
        judge_encounters(traj, [np.ones((1, 2), bool)] * T, classes, 1)
    with pytest.raises(ValueError, match="safe_distance"):
        judge_encounters(traj, live, classes, 1, safe_distance=-1.0)


# ---------------------------------------------------------------- summary and config
def enc(
    cls: str, compliant: bool | None, kept: bool = True, risk: bool = True, side: str = "port", bearing: float = 20.0
) -> Encounter:
    dcpa, start = (10.0 if risk else 60.0), (-bearing if side == "port" else bearing)
    return Encounter(0, 0, 1, False, cls, 0, 5, 9, 100.0, start, side, dcpa, risk, 30.0, -90.0, "port", False, False,
                     False, 0.0, kept, compliant)  # fmt: skip


def test_summarize_compliance_mixed():
    encounters = [
        enc("head_on", True),
        enc("head_on", False),
        enc("give_way", True),
        enc("give_way", True),
        enc("give_way", False),
        enc("overtaking", True),
        enc("stand_on", None, kept=True),
        enc("stand_on", None, kept=False),
        enc("stand_on", None, kept=False),
        enc("stand_on", None, kept=False),
    ]
    s = summarize_compliance(encounters)
    assert s["colreg_compliance"] == pytest.approx(100 * 4 / 6)
    assert s["compliance_by_class"] == pytest.approx(
        {"head_on": 50.0, "give_way": 100 * 2 / 3, "overtaking": 100.0, "stand_on": 25.0}
    )
    assert s["encounters"] == {"head_on": 2, "give_way": 3, "overtaking": 1, "stand_on": 4, "total": 10}
    assert s["head_on_by_side_at_start"] == {"port": {"compliance": 50.0, "encounters": 2},
                                             "starboard": {"compliance": None, "encounters": 0}}  # fmt: skip
    keys = ("colreg_compliance", "compliance_by_class", "encounters", "head_on_by_side_at_start",
            "head_on_by_bearing_at_start")  # fmt: skip
    assert s["at_risk"] == {k: s[k] for k in keys}


def test_head_on_split_by_side_at_start():
    starboard = {"side": "starboard"}
    encounters = [enc("head_on", True), enc("head_on", False, **starboard),
                  enc("head_on", False, risk=False, **starboard), enc("give_way", False, **starboard)]  # fmt: skip
    s = summarize_compliance(encounters)
    assert s["head_on_by_side_at_start"] == {"port": {"compliance": 100.0, "encounters": 1},
                                             "starboard": {"compliance": 0.0, "encounters": 2}}  # fmt: skip
    assert s["at_risk"]["head_on_by_side_at_start"]["starboard"] == {"compliance": 0.0, "encounters": 1}


def test_head_on_split_by_bearing_at_start():
    # |bearing| bands [0, 10), [10, 40), [40, 90], each side apart: an edge goes to the band above, 90 to the last.
    stbd = {"side": "starboard"}
    encounters = [enc("head_on", True, bearing=0.0), enc("head_on", False, bearing=9.9),
                  enc("head_on", True, bearing=10.0), enc("head_on", False, bearing=40.0, **stbd),
                  enc("head_on", False, bearing=90.0, **stbd), enc("head_on", True, bearing=39.0, risk=False, **stbd),
                  enc("give_way", False, bearing=5.0)]  # fmt: skip
    s = summarize_compliance(encounters)
    assert s["head_on_by_bearing_at_start"] == {
        "port": {"0-10": {"compliance": 50.0, "encounters": 2}, "10-40": {"compliance": 100.0, "encounters": 1},
                 "40-90": {"compliance": None, "encounters": 0}},
        "starboard": {"0-10": {"compliance": None, "encounters": 0}, "10-40": {"compliance": 100.0, "encounters": 1},
                      "40-90": {"compliance": 0.0, "encounters": 2}},
    }  # fmt: skip
    assert s["at_risk"]["head_on_by_bearing_at_start"]["starboard"]["10-40"] == {"compliance": None, "encounters": 0}
    for side in ("port", "starboard"):  # the bands partition each side
        bands = s["head_on_by_bearing_at_start"][side].values()
        assert sum(b["encounters"] for b in bands) == s["head_on_by_side_at_start"][side]["encounters"]


def test_summarize_compliance_at_risk_keeps_only_encounters_at_risk():
    encounters = [enc("head_on", True), enc("head_on", False, risk=False), enc("give_way", False, risk=False),
                  enc("overtaking", True, risk=False)]  # fmt: skip
    s = summarize_compliance(encounters)
    assert s["colreg_compliance"] == 50.0
    assert s["at_risk"]["colreg_compliance"] == 100.0
    assert s["at_risk"]["encounters"] == {"head_on": 1, "give_way": 0, "overtaking": 0, "stand_on": 0, "total": 1}
    assert s["at_risk"]["compliance_by_class"]["give_way"] is None


def test_dcpa_at_start_is_the_straight_line_closest_distance():
    # Head-on, 100 m apart, the other ship 30 m to starboard: on straight lines they pass 30 m apart
    # (starboard to starboard, a violation of the literal rule, but no risk of collision).
    offset = only(judge([straight(175, 100, 0, 2.0), straight(205, 200, 180, 2.0)]), "head_on")
    assert offset.dcpa_at_start == pytest.approx(30.0, abs=1e-6)
    assert not offset.at_risk and offset.compliant is False
    # Dead ahead on reciprocal courses: DCPA 0, at risk.
    dead = only(judge([straight(175, 100, 0, 2.0), straight(175, 200, 180, 2.0)]), "head_on")
    assert dead.dcpa_at_start == pytest.approx(0.0, abs=1e-6) and dead.at_risk
    # Crossing at right angles, the other from starboard: own (0, 0) north at 2 m/s, other (60, 60) west at
    # 2 m/s; relative position (60, 60), relative velocity (-2, -2): they would collide, DCPA 0.
    cross = only(judge([straight(100, 100, 0, 2.0), straight(160, 160, 270, 2.0)]), "give_way")
    assert cross.dcpa_at_start == pytest.approx(0.0, abs=1e-6)
    assert judge([straight(175, 100, 0, 2.0), straight(205, 200, 180, 2.0)],
                 compliance=ComplianceConfig(risk_distance=31.0))[0].at_risk  # fmt: skip


def test_summarize_compliance_empty():
    s = summarize_compliance([])
    assert s["colreg_compliance"] is None
    assert s["compliance_by_class"] == dict.fromkeys(("head_on", "give_way", "overtaking", "stand_on"))
    assert s["encounters"]["total"] == 0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"safe_distance": 0.0}, "safe_distance"),
        ({"safe_distance": -3}, "safe_distance"),
        ({"safe_distance": float("nan")}, "safe_distance"),
        ({"safe_distance": True}, "safe_distance"),
        ({"stand_on_heading_change": 0}, "stand_on_heading_change"),
        ({"stand_on_heading_change": 200}, "stand_on_heading_change"),
        ({"stand_on_heading_change": "10"}, "stand_on_heading_change"),
        ({"risk_distance": 0}, "risk_distance"),
        ({"risk_distance": "26"}, "risk_distance"),
    ],
)
def test_compliance_config_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ComplianceConfig(**kwargs)


def test_compliance_config_defaults():
    c = ComplianceConfig()
    assert c.safe_distance is None and c.stand_on_heading_change == 10.0
    assert ComplianceConfig(safe_distance=30).safe_distance == 30


# ---------------------------------------------------------------- end to end
def test_run_episodes_on_the_head_on_scenario():
    path_ = scenario_path("head_on")
    config, _ = make_world_config(path_, None, {})
    world = World(config, 1, scenario=load_scenario(path_, config))
    world.reset()
    rec = run_episodes(config, GoalSeeker(), record=True, world=world)
    encounters = judge_records(rec, config)
    head_on = [e for e in encounters if e.colreg_class == "head_on" and e.other == 1]
    assert len(head_on) == 1
    e = head_on[0]
    assert e.start_step <= e.cpa_step <= e.end_step < len(rec.trajectories)
    # The goal seeker ignores the mover and runs into it, dead ahead.
    assert OUTCOME_NAMES[int(rec.outcome[0])] == "ship"
    assert e.cpa_distance <= config.world.hitbox_radius and e.compliant is False
    summary = summarize_compliance(encounters)
    assert summary["encounters"]["head_on"] == 1 and summary["colreg_compliance"] == 0.0
