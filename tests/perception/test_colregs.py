"""COLREG classification against a hand-built table of encounters (SPEC §6).

The observer is at the origin, heading north at 3 m/s unless a case says otherwise; targets are placed by
hand, and each expected class was worked out on paper from the rules in SPEC §6.
"""

import math

import numpy as np
import pytest

from marine_pz.core.config import EnvConfig
from marine_pz.perception import colregs
from marine_pz.perception.colregs import classify

OWN = {"x": 0.0, "y": 0.0, "heading": 0.0, "speed": 3.0}


def at(bearing_deg: float, distance: float) -> tuple[float, float]:
    """World position at a true bearing and distance from the origin."""
    b = math.radians(bearing_deg)
    return distance * math.sin(b), distance * math.cos(b)


# (case, own overrides, target (x, y, heading, speed), expected)
TABLE = [
    # --- head-on: course difference within 20° of reciprocal, target ahead
    ("dead ahead, reciprocal", {}, (0, 100, 180, 3), "head_on"),
    ("diff 161", {}, (0, 100, 161, 3), "head_on"),
    ("diff -161", {}, (0, 100, 199, 3), "head_on"),
    ("diff 160 (boundary)", {}, (0, 100, 160, 3), "head_on"),
    ("diff -160 (boundary)", {}, (0, 100, 200, 3), "head_on"),
    ("fine on the starboard bow", {}, (30, 100, 180, 3), "head_on"),
    ("fine on the port bow", {}, (-30, 100, 180, 3), "head_on"),
    ("close and slow", {}, (0, 50, 175, 1), "head_on"),
    ("own heading east", {"heading": 90}, (100, 0, 270, 3), "head_on"),
    ("own heading 45", {"heading": 45, "speed": 2}, (70, 70, 225, 2), "head_on"),
    ("across north", {"heading": 350}, (*at(350, 100), 170, 3), "head_on"),
    ("abeam but ahead", {}, (80, 10, 180, 3), "head_on"),
    ("far ahead", {}, (0, 500, 180, 3), "head_on"),
    ("diff 159 dead ahead: a crossing", {}, (0, 100, 159, 3), "give_way"),
    ("reciprocal but astern", {}, (0, -100, 180, 3), None),
    # --- overtaking: own ship in the target's stern sector and faster
    ("right astern of a slower ship", {}, (0, 50, 0, 2), "overtaking"),
    ("equal speeds: no overtaking", {}, (0, 50, 0, 3), None),
    ("fine on the bow, same course", {}, (10, 50, 10, 1), "overtaking"),
    ("port bow, slower", {}, (-20, 40, 350, 1), "overtaking"),
    ("135 deg from its course", {}, (30, 30, 0, 1), "overtaking"),
    ("104 deg from its course: abeam", {}, (40, 10, 0, 1), None),
    ("113 deg: inside the sector", {}, (*at(113, -100), 0, 1), "overtaking"),
    ("112 deg: outside the sector", {}, (*at(112, -100), 0, 1), None),
    ("own heading east", {"heading": 90, "speed": 4}, (50, 0, 90, 2), "overtaking"),
    ("own heading 200", {"heading": 200, "speed": 5}, (*at(200, 60), 200, 1), "overtaking"),
    ("overtaking before give-way", {}, (20, 40, 330, 1), "overtaking"),
    ("far ahead, slower", {}, (0, 300, 0, 1), "overtaking"),
    ("target astern but slower", {}, (0, -50, 0, 1), None),
    ("own heading west", {"heading": 270, "speed": 5}, (*at(270, 80), 270, 2), "overtaking"),
    ("nearly right astern of it", {}, (5, 100, 355, 2), "overtaking"),
    ("115 deg from its course", {}, (-50, 50, 20, 1), "overtaking"),
    # --- give-way: target on the starboard bow, courses converging ahead within the horizon
    ("starboard crossing", {}, (100, 100, 270, 3), "give_way"),
    ("close starboard crossing", {}, (50, 50, 270, 3), "give_way"),
    ("bearing 90 (boundary)", {}, (100, 0, 300, 3), "give_way"),
    ("bearing 91: abaft the beam", {}, (*at(91, 100), 300, 3), None),
    ("bearing 0 (boundary)", {}, (0, 80, 270, 3), "give_way"),
    ("heading south-west", {}, (60, 60, 240, 3), "give_way"),
    ("fine bow", {}, (30, 100, 250, 3), "give_way"),
    ("crossing point beyond the horizon", {}, (200, 200, 270, 3), None),
    ("heading away", {}, (100, 100, 90, 3), None),
    ("own heading east", {"heading": 90}, (100, -100, 0, 3), "give_way"),
    ("slow target", {}, (40, 80, 270, 1), "give_way"),
    ("nearly dead ahead", {}, (10, 110, 260, 3), "give_way"),
    ("nearly abeam", {}, (119, 1, 270, 3), "give_way"),
    ("own heading south", {"heading": 180, "speed": 2}, (-50, -80, 90, 3), "give_way"),
    # --- stand-on: port-side crossing, or being overtaken
    ("port crossing", {}, (-100, 100, 90, 3), "stand_on"),
    ("close port crossing", {}, (-50, 50, 90, 3), "stand_on"),
    ("bearing -90 (boundary)", {}, (-100, 0, 60, 3), "stand_on"),
    ("bearing -91", {}, (*at(-91, 100), 60, 3), None),
    ("fine port bow", {}, (-30, 100, 110, 3), "stand_on"),
    ("own heading east", {"heading": 90}, (100, 100, 180, 3), "stand_on"),
    ("overtaken from astern", {}, (0, -50, 0, 5), "stand_on"),
    ("overtaken from the port quarter", {}, (-30, -60, 10, 5), "stand_on"),
    ("overtaken from the starboard quarter", {}, (30, -60, 350, 5), "stand_on"),
    ("slow port crossing", {}, (-40, 80, 90, 1), "stand_on"),
    ("nearly dead ahead, port", {}, (-10, 110, 100, 3), "stand_on"),
    ("port crossing point beyond the horizon", {}, (-200, 200, 90, 3), None),
    ("port side, heading away", {}, (-100, 100, 270, 3), None),
    ("astern at equal speed", {}, (0, -50, 0, 3), None),
    ("port crossing from ahead", {}, (-60, 60, 120, 3), "stand_on"),
    ("own heading south, port crossing", {"heading": 180, "speed": 2}, (50, -80, 270, 3), "stand_on"),
]


@pytest.mark.parametrize(("case", "own", "target", "expected"), TABLE, ids=[row[0] for row in TABLE])
def test_classify_table(case, own, target, expected):
    x, y, heading, speed = target
    got = classify({**OWN, **own}, {"x": x, "y": y, "heading": heading, "speed": speed})
    assert got == expected, case


def test_table_has_a_dozen_encounters_per_class():
    counts = {c: sum(1 for row in TABLE if row[3] == c) for c in colregs.CLASS_NAMES}
    assert all(n >= 12 for c, n in counts.items() if c is not None), counts


def moved(ship: dict, turn: float, shift: np.ndarray) -> dict:
    """The ship after rotating the picture clockwise by ``turn`` degrees about the origin, then shifting it."""
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    x, y = ship["x"], ship["y"]
    return {
        **ship,
        "x": x * c + y * s + shift[0],
        "y": -x * s + y * c + shift[1],
        "heading": (ship["heading"] + turn) % 360,
    }


def test_classification_is_invariant_under_rotation_and_translation():
    rng = np.random.default_rng(0)
    for _ in range(200):
        own = {"x": 0.0, "y": 0.0, "heading": rng.uniform(0, 360), "speed": rng.uniform(1, 5)}
        tgt = {"x": rng.uniform(-150, 150), "y": rng.uniform(-150, 150), "heading": rng.uniform(0, 360)}
        tgt["speed"] = rng.uniform(1, 5)
        turn, shift = rng.uniform(0, 360), rng.uniform(-100, 100, 2)
        assert classify(moved(own, turn, shift), moved(tgt, turn, shift)) == classify(own, tgt)


def test_batched_classifier_matches_the_single_pair_function():
    rng = np.random.default_rng(1)
    n = 500
    dx, dy = rng.uniform(-150, 150, n), rng.uniform(-150, 150, n)
    oh, th = rng.uniform(0, 360, n), rng.uniform(0, 360, n)
    os_, ts = rng.uniform(1, 5, n), rng.uniform(1, 5, n)
    cfg = EnvConfig()
    codes = colregs.classify_batch(dx, dy, oh, os_, th, ts, cfg.colreg, cfg.grid.horizon)
    assert codes.dtype == np.int8 and codes.shape == (n,)
    for k in range(n):
        own = {"x": 0, "y": 0, "heading": oh[k], "speed": os_[k]}
        tgt = {"x": dx[k], "y": dy[k], "heading": th[k], "speed": ts[k]}
        assert colregs.CLASS_NAMES[codes[k]] == classify(own, tgt)
    assert len(set(codes.tolist())) == 5  # every class occurs among random encounters


def test_head_on_tolerance_allows_the_papers_literal_reading():
    # |Δψ| + 20 in [160, 200] read literally is a 140-180 deg course difference.
    target = {"x": 0, "y": 100, "heading": 145, "speed": 3}
    assert classify(OWN, target) != "head_on"
    assert classify(OWN, target, EnvConfig.from_flat(head_on_tolerance=40)) == "head_on"


@pytest.mark.parametrize(
    ("bearing_max", "bearing", "heading", "expected"),
    [
        (45, 44, 270, "give_way"),
        (45, 45, 270, "give_way"),  # the boundary is inside
        (45, 46, 270, None),
        (45, -44, 90, "stand_on"),
        (45, -46, 90, None),
        (90, 100, 315, None),  # abaft the beam
        (120, 100, 315, "give_way"),
        (100, 100, 315, "give_way"),
        (120, -100, 45, "stand_on"),
    ],
)
def test_give_way_bearing_max_bounds_the_crossing_sector(bearing_max, bearing, heading, expected):
    # Converging courses that cross the own track ahead, within the horizon: only the bearing decides.
    x, y = at(bearing, 60)
    target = {"x": x, "y": y, "heading": heading, "speed": 3.0}
    assert classify(OWN, target, EnvConfig.from_flat(give_way_bearing_max=bearing_max)) == expected


def test_classify_names_missing_keys():
    with pytest.raises(ValueError, match="speed"):
        classify({"x": 0, "y": 0, "heading": 0}, {"x": 0, "y": 1, "heading": 0, "speed": 1})


def test_the_rules_reading_draws_the_judge_s_roles_while_at_risk():
    import numpy as np

    from marine_pz.core.config import EnvConfig, JudgeConfig
    from marine_pz.perception.colregs import GIVE_WAY, HEAD_ON, NONE, OVERTAKING, STAND_ON
    from marine_pz.perception.grid import GridLayout
    from marine_pz.perception.rules_reading import rules_classes

    cfg = JudgeConfig()

    def code(dx, dy, own_h, own_s, other_h, other_s):
        return int(rules_classes(np.array(dx), np.array(dy), own_h, own_s, other_h, other_s, cfg))

    assert code(0.0, 100.0, 0.0, 3.0, 180.0, 3.0) == HEAD_ON  # dead ahead, reciprocal, closing
    assert code(45.0, 45.0, 0.0, 3.0, 270.0, 3.0) == GIVE_WAY  # from starboard, on a collision course
    assert code(-45.0, 45.0, 0.0, 3.0, 90.0, 3.0) == STAND_ON  # from port
    assert code(0.0, 40.0, 0.0, 4.0, 0.0, 1.0) == OVERTAKING  # coming up from astern of a slower ship
    assert code(0.0, -40.0, 0.0, 1.0, 0.0, 4.0) == STAND_ON  # being overtaken
    assert code(50.0, 100.0, 0.0, 3.0, 180.0, 3.0) == NONE  # reciprocal but passing 50 m off: no risk
    assert code(0.0, 200.0, 0.0, 3.0, 180.0, 3.0) == NONE  # beyond 120 m
    # The grid: a stand-on target's rays decay by stand_on_decay, overtaking is drawn as give-way.
    paper = GridLayout.from_config(EnvConfig.from_flat()).ray_weights
    rules = GridLayout.from_config(EnvConfig.from_flat(colreg_reading="rules", stand_on_decay=0.4)).ray_weights
    np.testing.assert_array_equal(paper[[NONE, HEAD_ON, GIVE_WAY]], rules[[NONE, HEAD_ON, GIVE_WAY]])
    np.testing.assert_allclose(rules[STAND_ON], -0.8 * 0.4 ** np.arange(1, 11)[None].repeat(3, 0), rtol=1e-6)
    np.testing.assert_array_equal(rules[OVERTAKING], rules[GIVE_WAY])
    assert not np.array_equal(paper[STAND_ON], rules[STAND_ON])


def test_a_world_in_the_rules_reading_reports_and_draws_those_classes():
    import numpy as np

    import marine_pz
    from marine_pz.perception.colregs import CLASS_NAMES

    ships = [{"role": "agent", "x": 175, "y": 100, "heading": 0, "speed": 3, "goal": [175, 330]},
             {"role": "mover", "behavior": "constant", "x": 130, "y": 145, "heading": 90, "speed": 3}]  # fmt: skip
    grids = {}
    for reading in ("paper", "rules"):
        env = marine_pz.parallel_env(scenario={"size": 350.0, "ships": ships}, colreg_reading=reading)
        obs, infos = env.reset(seed=0)
        grids[reading] = obs["ship_0"]
        assert infos["ship_0"]["colregs"] == {"mover_0": "stand_on"}  # from port at risk, in both readings
        assert CLASS_NAMES[int(env.world.classes[0, 0, 1])] == "stand_on"
    assert not np.array_equal(grids["paper"], grids["rules"])  # the stand-on cone is fainter
    assert np.abs(grids["rules"]).sum() < np.abs(grids["paper"]).sum()
    with pytest.raises(ValueError, match="colreg_reading"):
        marine_pz.parallel_env(colreg_reading="literal")


def test_the_distance_comparisons_decide_as_the_hypot_does():
    # classify_pair compares with multiples of r = hypot(ex, ey) through _exceeds, which skips the hypot where
    # the squares decide: the same answers everywhere, at the boundary too (numpy's hypot, the C library's, is
    # the reference: Python's math.hypot rounds differently in the last bit).
    import numpy as np

    from marine_pz.perception.colregs import _exceeds

    rng = np.random.default_rng(0)
    ex, ey = rng.uniform(-300, 300, 20_000), rng.uniform(-300, 300, 20_000)
    k = rng.choice([0.3826834323650898, -0.3826834323650898, 1.7453292519943295e-08, 0.0, 2.0], 20_000)
    r = np.hypot(ex, ey)
    v = np.concatenate([rng.uniform(-400, 400, 10_000), (k * r)[10_000:] * rng.choice([1.0, 1 + 1e-15, 1 - 1e-15],
                                                                                      10_000)])  # fmt: skip
    v[:100], ex[:50], ey[:50] = 0.0, 0.0, 0.0  # zero values and zero distances
    got = [_exceeds(a, b, c, d) for a, b, c, d in zip(v, k, ex, ey, strict=True)]
    want = [bool(a > b * np.hypot(c, d)) for a, b, c, d in zip(v, k, ex, ey, strict=True)]  # libm, as numpy
    assert got == want
    assert 0 < sum(want) < len(want)
