"""The collision grid against hand computations (SPEC §5, §6)."""

import numpy as np
import pytest
from helpers import grid

from marine_pz.core.config import EnvConfig
from marine_pz.perception import colregs
from marine_pz.perception.grid import GridLayout, build_grids, cell_centers

D = 0.85


def cell_at(cx: float, cy: float, config: EnvConfig | None = None) -> int:
    """Index of the cell whose centre is (cx, cy) in the ego frame."""
    centers = cell_centers(config)
    hit = np.flatnonzero((centers[:, 0] == cx) & (centers[:, 1] == cy))
    assert hit.size == 1, (cx, cy)
    return int(hit[0])


def square(ix: int, iy: int) -> int:
    """Cell of the square [ix·15 - 120, ...) × [iy·15 - 120, ...) (default grid)."""
    return cell_at(-120 + 15 * ix + 7.5, -120 + 15 * iy + 7.5)


def expect(values: dict[int, list[float]]) -> np.ndarray:
    out = np.zeros(208, np.float32)
    for cell, weights in values.items():
        out[cell] = np.mean(weights)
    return out


def test_208_cells_in_algorithm_1_order():
    c = cell_centers()
    assert c.shape == (208, 2)
    # Outer loop over x, inner over y: x never decreases, and y increases within one column.
    assert np.all(np.diff(c[:, 0]) >= 0)
    for x in np.unique(c[:, 0]):
        assert np.all(np.diff(c[c[:, 0] == x, 1]) > 0)
    assert c[0].tolist() == [-112.5, -37.5]  # first column's lowest square whose centre is inside
    assert np.all(np.hypot(c[:, 0], c[:, 1]) < 120)
    # Centres on the 7.5 + 15 k lattice, symmetric about both axes.
    assert np.allclose(np.mod(c + 7.5, 15), 0)
    assert {tuple(p) for p in c} == {(-x, y) for x, y in c} == {(x, -y) for x, y in c}


def test_goal_within_the_horizon_lands_in_its_cell():
    g = grid(goal=(175 + 30, 175 + 45))
    assert g[square(10, 11)] == pytest.approx(1.0)  # ego (30, 45) -> square (150/15, 165/15)
    assert np.count_nonzero(g) == 1


def test_rotation_to_the_ego_frame():
    # Heading east: world (+45, -30) is 30 m to starboard and 45 m ahead.
    g = grid(own=(175, 175, 90), goal=(175 + 45, 175 - 30))
    assert g[square(10, 11)] == pytest.approx(1.0)
    assert np.count_nonzero(g) == 1


def test_relative_goal_at_half_the_horizon():
    g = grid(own=(175, 175, 0), goal=(175, 175 + 200))  # 200 m ahead -> drawn at (0, 60)
    assert g[cell_at(7.5, 67.5)] == pytest.approx(1.0)
    assert np.count_nonzero(g) == 1
    g = grid(own=(0, 0, 0), goal=(300, 300), config=EnvConfig.from_flat(arena_size=1000.0))
    # Bearing 45°: (42.4, 42.4) from an observer at the corner (walls everywhere behind and left).
    assert g[cell_at(37.5, 37.5)] == pytest.approx(1.0)


def test_static_obstacle_and_goal_share_a_cell():
    g = grid(goal=(175 - 20, 175 - 50), statics=[(175 - 25, 175 - 55)])
    assert g[cell_at(-22.5, -52.5)] == pytest.approx((1.0 - 0.9) / 2)
    assert np.count_nonzero(g) == 1


def test_static_beyond_the_horizon_is_ignored():
    g = grid(statics=[(175 + 100, 175 + 100)])  # 141 m away
    assert np.count_nonzero(g) == 1  # only the relative goal


def test_walls_weigh_every_cell_whose_centre_is_outside():
    # 20 m from the west wall, heading north: centres at ego x <= -22.5 lie at world x < 0.
    g = grid(own=(20, 175, 0), goal=(330, 175))  # goal far east -> relative goal at (60, 0)
    centers = cell_centers()
    outside = centers[:, 0] < -20
    assert np.allclose(g[outside], -0.9)
    assert g[cell_at(67.5, 7.5)] == pytest.approx(1.0)
    assert np.count_nonzero(g) == outside.sum() + 1
    # The same wall seen heading east is behind the ship.
    g = grid(own=(20, 175, 90), goal=(330, 175))
    assert np.allclose(g[centers[:, 1] < -20], -0.9)


def test_wall_weight_joins_the_mean_of_its_cell():
    # The goal at ego (-30, 5), square [-30, -15) × [0, 15), whose centre (-22.5, 7.5) is at world x = -2.5.
    g = grid(own=(20, 175, 0), goal=(20 - 30, 175 + 5))
    assert g[cell_at(-22.5, 7.5)] == pytest.approx((1.0 - 0.9) / 2)


def _mover_case(classes, cone=90.0):
    """A ship at ego (30, 60) heading east at 2 m/s; with a 90° cone its side rays run north and south."""
    config = EnvConfig.from_flat(cone_half_angle=cone)
    return grid(ships=[(175 + 30, 175 + 60, 90, 2.0)], classes=classes, config=config), config


def _hand_mover(centre_f, starboard_f, port_f):
    """Cells of the ship at (30, 60) [square (10, 12)] and its three rays, points 6 m apart (2 m/s × 3 s).

    Centre ray (east): x = 30 + 6i -> squares 10 (i=1,2), 11 (3,4), 12 (5,6,7), 13 (8,9), 14 (10).
    Starboard-side ray (ψ+90 = south): y = 60 - 6i -> 11 (i=1,2), 10 (3,4,5), 9 (6,7), 8 (8,9,10).
    Port-side ray (ψ-90 = north): y = 60 + 6i -> 12 (i=1,2), 13 (3,4), 14 (5,6,7), 15 (8,9); i=10 is at
    (30, 120), beyond the horizon.
    """
    w = lambda f, i: -0.8 * f(i)  # noqa: E731
    cells: dict[int, list[float]] = {square(10, 12): [-0.8]}
    for iy, ii in ((12, (1, 2)), (13, (3, 4)), (14, (5, 6, 7)), (15, (8, 9))):
        cells.setdefault(square(10, iy), []).extend(w(port_f, i) for i in ii)
    for iy, ii in ((11, (1, 2)), (10, (3, 4, 5)), (9, (6, 7)), (8, (8, 9, 10))):
        cells.setdefault(square(10, iy), []).extend(w(starboard_f, i) for i in ii)
    for ix, ii in ((10, (1, 2)), (11, (3, 4)), (12, (5, 6, 7)), (13, (8, 9)), (14, (10,))):
        cells.setdefault(square(ix, 12), []).extend(w(centre_f, i) for i in ii)
    cells.setdefault(cell_at(7.5, 67.5), []).append(1.0)  # the relative goal (north, 170 m away)
    return expect(cells)


def test_prediction_cone_default_weights():
    g, _ = _mover_case([colregs.NONE])
    decay = lambda i: D**i  # noqa: E731
    np.testing.assert_allclose(g, _hand_mover(decay, decay, decay), atol=1e-6)


def test_head_on_weights():
    g, _ = _mover_case([colregs.HEAD_ON])
    np.testing.assert_allclose(g, _hand_mover(lambda i: D**i, lambda i: 1.0, lambda i: 0.7**i), atol=1e-6)


def test_give_way_weights():
    g, _ = _mover_case([colregs.GIVE_WAY])
    one = lambda i: 1.0  # noqa: E731
    np.testing.assert_allclose(g, _hand_mover(one, one, one), atol=1e-6)


@pytest.mark.parametrize("code", [colregs.OVERTAKING, colregs.STAND_ON])
def test_other_classes_keep_the_default_weights(code):
    g, _ = _mover_case([code])
    ref, _ = _mover_case([colregs.NONE])
    np.testing.assert_array_equal(g, ref)


def test_colregs_off_ignores_the_classes():
    config = EnvConfig.from_flat(cone_half_angle=90.0, colregs=False)
    off = grid(ships=[(205, 235, 90, 2.0)], classes=[colregs.HEAD_ON], config=config)
    ref, _ = _mover_case([colregs.NONE])
    np.testing.assert_array_equal(off, ref)


def test_predictions_at_3_to_30_seconds_only():
    layout = GridLayout.from_config(EnvConfig())
    assert layout.prediction_times.tolist() == [3.0 * n for n in range(1, 11)]
    # A ship 100 m astern heading north at 1 m/s: its centre-ray points at 103..130 m astern... i.e. the
    # ship (-100) and points at -97, ..., -70 m: cells of y = -100 (square 1) and -97..-70 (squares 1..3).
    config = EnvConfig.from_flat(cone_half_angle=0.0)
    g = grid(ships=[(175, 75, 0, 1.0)], config=config)
    ys = -100 + 3 * np.arange(1, 11)  # 1 m/s × 3..30 s
    cells: dict[int, list[float]] = {square(8, 1): [-0.8]}
    for i, y in enumerate(ys, start=1):
        cells.setdefault(square(8, int((y + 120) // 15)), []).extend([-0.8 * D**i] * 3)
    cells.setdefault(cell_at(7.5, 67.5), []).append(1.0)
    np.testing.assert_allclose(g, expect(cells), atol=1e-6)


def test_floor_and_nearest_mappings_differ_as_documented():
    # A goal at ego (14, 44): floor -> square [0, 15) × [30, 45); Algorithm 3 rounds to corner (15, 45).
    floor = grid(goal=(175 + 14, 175 + 44))
    nearest = grid(goal=(175 + 14, 175 + 44), config=EnvConfig.from_flat(cell_mapping="nearest"))
    assert floor[cell_at(7.5, 37.5)] == pytest.approx(1.0)
    assert nearest[cell_at(22.5, 52.5)] == pytest.approx(1.0)


@pytest.mark.parametrize(("horizon", "cell_size"), [(120.0, 15.0), (100.0, 12.5), (91.0, 13.0)])
def test_points_on_a_square_edge_fall_in_the_square_they_bound_from_below(horizon, cell_size):
    # Floor division of SPEC §5: ix = floor((x + h)/d). Every point of the lattice of square edges (and
    # half-way along them), negative side included, against that formula in exact arithmetic.
    config = EnvConfig.from_flat(horizon=horizon, cell_size=cell_size)
    layout = GridLayout.from_config(config)
    n = config.grid.cells_per_side
    centres = {(round(cx, 6), round(cy, 6)): k for k, (cx, cy) in enumerate(layout.centers)}
    edges = -horizon + cell_size * np.arange(n + 1)
    halves = -horizon + cell_size * (np.arange(n) + 0.5)
    on_x = [(x, y) for x in edges for y in np.concatenate([edges, halves])]
    points = np.array(on_x + [(y, x) for x, y in on_x])
    inside = np.hypot(points[:, 0], points[:, 1]) <= horizon
    points = points[inside]
    ix = np.floor((points + horizon) / cell_size + 1e-9).astype(int)  # exact: the points are on the lattice
    lower = -horizon + cell_size * ix
    expected = [centres.get((round(cx, 6), round(cy, 6)), layout.n_cells) for cx, cy in lower + cell_size / 2]
    np.testing.assert_array_equal(layout.cell_index(points[:, 0], points[:, 1]), expected)


def test_a_static_on_a_negative_cell_edge_through_the_env():
    # Heading 0 and whole-metre positions give exact ego offsets: the static at ego (-90, 7.5) lies on the
    # edge between the squares [-105, -90) and [-90, -75); floor division puts it in the latter.
    import marine_pz

    scenario = {"ships": [{"role": "agent", "x": 175, "y": 100, "heading": 0, "speed": 3, "goal": [175, 310]},
                          {"role": "static", "x": 85, "y": 107.5}]}  # fmt: skip
    obs, _ = marine_pz.parallel_env(scenario=scenario).reset(seed=0)
    assert obs["ship_0"][cell_at(-82.5, 7.5)] == pytest.approx(-0.9)
    assert obs["ship_0"][cell_at(-97.5, 7.5)] == 0


def test_points_in_no_kept_cell_are_ignored():
    # Ego (110, 40): distance 117 m <= horizon, but the square's centre (112.5, 37.5) is kept while
    # (112.5, 52.5) is not: a point at (110, 50) (distance 120.8) is beyond the horizon anyway; a point at
    # (105, 60) (120.9 m) too. Use (100, 55): 114 m, square centre (97.5, 52.5) is kept.
    g = grid(goal=(175 + 100, 175 + 55))
    assert g[cell_at(97.5, 52.5)] == pytest.approx(1.0)
    g = grid(goal=(175 + 112, 175 + 44))  # 120.3 m: beyond the horizon -> relative goal at 60 m
    assert np.count_nonzero(g) == 1
    assert g[cell_at(97.5, 52.5)] == 0


def test_unseen_ships_and_inactive_observers():
    config = EnvConfig()
    layout = GridLayout.from_config(config)
    args = dict(
        own_x=np.array([[175.0, 100.0]]),
        own_y=np.array([[175.0, 100.0]]),
        own_heading=np.zeros((1, 2)),
        goal_x=np.array([[175.0, 100.0]]),
        goal_y=np.array([[200.0, 130.0]]),
        static_x=np.zeros((1, 0)),
        static_y=np.zeros((1, 0)),
        ship_x=np.array([[175.0, 100.0]]),
        ship_y=np.array([[175.0, 100.0]]),
        ship_heading=np.zeros((1, 2)),
        ship_speed=np.ones((1, 2)),
        ship_class=np.zeros((1, 2, 2), np.int8),
    )
    visible = ~np.eye(2, dtype=bool)[None]
    g = build_grids(layout, ship_visible=visible, **args)
    g_none = build_grids(layout, ship_visible=np.zeros_like(visible), **args)
    assert (g[0, 0] != g_none[0, 0]).any()  # observer 0 sees ship 1 (75 m away)
    assert np.count_nonzero(g_none[0, 0]) == 1  # only its goal
    g_off = build_grids(layout, ship_visible=visible, observer_active=np.array([[True, False]]), **args)
    np.testing.assert_array_equal(g_off[0, 0], g[0, 0])
    assert not g_off[0, 1].any()


def test_batched_builder_equals_one_call_per_observer():
    from marine_pz.world import World

    world = World(EnvConfig.from_flat(n_agents=4, n_movers=2), 8, rng=np.random.default_rng(0))
    world.reset()
    for _ in range(5):
        world.step(np.random.default_rng(1).integers(0, 5, (8, 4)))
    # The grids of the live agents (an agent that ended in the last step would get its final grid instead).
    world.just_ended[:] = False
    batched = world.observe()
    assert batched.shape == (8, 4, 208) and batched.dtype == np.float32
    moving = np.concatenate([world.alive, np.ones((8, 2), bool)], 1)
    for e in range(8):
        for a in range(4):
            seen = moving[e] & (np.arange(6) != a) & world.alive[e, a]
            one = build_grids(
                world.layout,
                own_x=world.x[e : e + 1, a : a + 1],
                own_y=world.y[e : e + 1, a : a + 1],
                own_heading=world.heading[e : e + 1, a : a + 1],
                goal_x=world.goal_x[e : e + 1, a : a + 1],
                goal_y=world.goal_y[e : e + 1, a : a + 1],
                static_x=world.static_x[e : e + 1],
                static_y=world.static_y[e : e + 1],
                ship_x=world.x[e : e + 1],
                ship_y=world.y[e : e + 1],
                ship_heading=world.heading[e : e + 1],
                ship_speed=world.speed[e : e + 1],
                ship_visible=seen[None, None],
                ship_class=world.classes[e : e + 1, a : a + 1],
                observer_active=world.alive[e : e + 1, a : a + 1],
            )
            np.testing.assert_allclose(batched[e, a], one[0, 0], atol=1e-6)


def _ego_targets(rows):
    """Ego-frame (x, y, relative course β in degrees, speed) rows -> x, y, vx, vy as the grid kernel has them."""
    rows = np.array(rows, dtype=np.float64)
    beta = np.deg2rad(rows[:, 2])
    f32 = lambda a: a.astype(np.float32).astype(np.float64)  # noqa: E731
    return f32(rows[:, 0]), f32(rows[:, 1]), f32(rows[:, 3] * np.sin(beta)), f32(rows[:, 3] * np.cos(beta))


def _cone_in_reach(layout, mx, my, vx, vy):
    """(n, 3) bool: ray_in_reach of every target and ray."""
    from marine_pz.perception.grid import ray_in_reach

    return np.array(
        [[ray_in_reach(*t, ray, layout.constants) for ray in range(3)] for t in zip(mx, my, vx, vy, strict=True)]
    )


def test_rays_out_of_reach_by_hand():
    layout = GridLayout.from_config(EnvConfig())
    # 200 m ahead: sailing away (out), sailing at us at 5 m/s (in: 50 m after 30 s); 260 m ahead coming at us
    # (in: 110 m), 275 m (out: 125 m, the side rays farther still); 200 m to port crossing to starboard
    # (in: 112 m at 30 s); the same ship 200 m to starboard sailing on to starboard (out).
    reach = _cone_in_reach(layout, *_ego_targets(
        [(0, 200, 0, 5), (0, 200, 180, 5), (0, 260, 180, 5), (0, 275, 180, 5), (-200, 100, 90, 5), (200, 100, 90, 5)]
    ))  # fmt: skip
    assert reach.any(axis=1).tolist() == [False, True, True, False, True, False]
    assert reach[1].tolist() == [True, True, True]  # 50 m after 30 s on the centre ray, about 65 m on the sides
    assert reach[2].tolist() == [True, False, False]  # only the centre ray comes within 120 m


def test_every_ray_left_out_has_all_its_points_beyond_the_horizon():
    layout = GridLayout.from_config(EnvConfig())
    rng = np.random.default_rng(0)
    n = 5_000
    rows = np.stack(
        [rng.uniform(-400, 400, n), rng.uniform(-400, 400, n), rng.uniform(-180, 180, n), rng.uniform(0, 5, n)], 1
    )
    mx, my, vx, vy = _ego_targets(rows)
    kept = _cone_in_reach(layout, mx, my, vx, vy)  # (n, 3)
    b = layout.prediction_basis.reshape(4, 3, -1)  # (4, ray, time)
    px = mx[:, None, None] + vx[:, None, None] * b[0] + vy[:, None, None] * b[1]
    py = my[:, None, None] + vx[:, None, None] * b[2] + vy[:, None, None] * b[3]
    reaches = (np.hypot(px, py) <= EnvConfig().grid.horizon).any(axis=2)  # (n, 3)
    assert not (reaches & ~kept).any()  # no ray with a point inside the horizon is left out
    assert reaches.sum() > 500  # (there are such rays)
    assert (~kept[~reaches]).mean() > 0.9  # and nearly every other ray is left out
