"""The collision grid against a reference builder written for reading (SPEC §1, §5, §6).

:func:`reference_grid` builds one observer's grid as SPEC §5 words it, line by line: a loop over the observed
points (the goal or relative goal, the static obstacles, each other ship and the prediction points of its three
rays, weighted with the COLREG ray decays of SPEC §6), a loop over the cells of Algorithm 1 and a loop over the
walls; plain Python floats and :mod:`math`, nothing vectorised. The COLREG class of each pair comes from
:func:`marine_pz.perception.colregs.classify` (or, in the rules reading,
:func:`marine_pz.perception.rules_reading.rules_classes`): the reference re-implements the grid, not the classifier.

The tests compare it with :func:`marine_pz.perception.grid.build_grids`, the vectorised kernel, on many random worlds
set up in and observed through :class:`marine_pz.world.World`, and on hand-picked edge cases.

The kernel computes its points in float32 (a few 1e-5 m of rounding at these distances), the reference in
float64: a point within :data:`EDGE_MARGIN` of a square's edge or of the horizon circle, or a cell centre that
close to a wall, may land on either side of it, so the random comparison leaves out the few observers that have
one (a handful, about one in two hundred; the edge cases, with exactly representable coordinates, pin those
boundaries down). Cell values agree to :data:`ATOL`: the kernel's prediction weights and its grids are float32.
"""

import math
from collections import Counter

import numpy as np
import pytest
from helpers import grid

from marine_pz.core.config import EnvConfig, GridConfig
from marine_pz.perception import colregs
from marine_pz.perception.grid import GridLayout
from marine_pz.perception.rules_reading import rules_classes
from marine_pz.world import World

ATOL = 1e-6
"""Largest difference allowed between a reference cell and the kernel's (float32) cell."""
EDGE_MARGIN = 2e-4
"""A point this close (m) to a boundary that decides its cell makes the comparison ambiguous."""


# ---------------------------------------------------------------------------------------------- the reference
def reference_squares(grid: GridConfig) -> list[tuple[int, int, float, float]]:
    """Algorithm 1: the squares [i, i + d_c) × [j, j + d_c), i, j = -r_h, -r_h + d_c, ... < r_h, kept when the
    centre lies strictly inside the horizon circle; outer loop over x, inner over y.

    Returns:
        ``(ix, iy, cx, cy)`` per kept square: its column and row from the lower left, and its ego-frame centre.
    """
    h, d = grid.horizon, grid.cell_size
    corners = []
    k = 0
    while -h + k * d < h - 1e-9:
        corners.append(k)
        k += 1
    kept = []
    for ix in corners:
        for iy in corners:
            cx = -h + ix * d + d / 2
            cy = -h + iy * d + d / 2
            if math.hypot(cx, cy) < h:
                kept.append((ix, iy, cx, cy))
    return kept


def reference_square(ex: float, ey: float, grid: GridConfig) -> tuple[int, int]:
    """The square (column, row) a point of the ego frame falls in."""
    h, d = grid.horizon, grid.cell_size
    if grid.cell_mapping == "floor":  # SPEC §5: floor division, the square that contains the point
        return math.floor((ex + h) / d), math.floor((ey + h) / d)
    # Algorithm 3: the lower corner is sign(m)·closestMultiple(|m|, d_c) (halves rounded up): the square whose
    # lower corner that is.
    corner_x = math.copysign(d * math.floor(abs(ex) / d + 0.5), ex)
    corner_y = math.copysign(d * math.floor(abs(ey) / d + 0.5), ey)
    return math.floor((corner_x + h) / d + 1e-9), math.floor((corner_y + h) / d + 1e-9)


def boundary_distance(ex: float, ey: float, grid: GridConfig) -> float:
    """How far (m) a point lies from the nearest boundary that decides where it counts: the horizon circle, and
    the squares' edges (floor) or the midpoints between multiples of the cell size (nearest)."""
    h, d = grid.horizon, grid.cell_size
    distance = abs(math.hypot(ex, ey) - h)
    for c in (ex, ey):
        u = (c + h) / d if grid.cell_mapping == "floor" else abs(c) / d + 0.5
        distance = min(distance, abs(u - round(u)) * d)
    return distance


def ray_decays(config: EnvConfig, code: int) -> list[tuple[float, float]]:
    """(course offset in degrees, decay) of a target's three prediction rays: SPEC §5, and §6 when the COLREG
    encoding is on (in the rules reading, an overtaken target is drawn as a give-way one and a stand-on target
    with ``stand_on_decay``, as ``ColregConfig.colreg_reading`` says)."""
    g, c = config.grid, config.colreg
    rules = c.colreg_reading == "rules"
    centre = starboard_side = port_side = g.prediction_decay
    if c.colregs and code == colregs.HEAD_ON:
        starboard_side = c.head_on_starboard_decay  # the target's ψ + cone
        port_side = c.head_on_port_decay  # the target's ψ - cone
    elif c.colregs and (code == colregs.GIVE_WAY or (rules and code == colregs.OVERTAKING)):
        centre = starboard_side = port_side = c.give_way_decay
    elif c.colregs and rules and code == colregs.STAND_ON:
        centre = starboard_side = port_side = c.stand_on_decay
    return [(0.0, centre), (g.cone_half_angle, starboard_side), (-g.cone_half_angle, port_side)]


def reference_grid(config: EnvConfig, own, goal, statics, ships) -> tuple[list[float], float]:
    """One observer's collision grid, from SPEC §5-§6.

    Args:
        config: the environment config.
        own: the observer's ``(x, y, heading)`` (m, m, nautical degrees).
        goal: its goal ``(x, y)``.
        statics: the static obstacles' ``(x, y)``.
        ships: the ships it sees, ``(x, y, heading, speed, COLREG code of the pair)``.

    Returns:
        The cell values in Algorithm 1's order, and the distance (m) from the nearest point or cell centre to a
        boundary that decides where it counts (see :data:`EDGE_MARGIN`).
    """
    g = config.grid
    h = g.horizon
    x0, y0, heading0 = own
    cos_h, sin_h = math.cos(math.radians(heading0)), math.sin(math.radians(heading0))

    def ego(x: float, y: float) -> tuple[float, float]:
        # SPEC §1: the observer at the origin, its bow along +y, starboard along +x.
        dx, dy = x - x0, y - y0
        return dx * cos_h - dy * sin_h, dx * sin_h + dy * cos_h

    points = []  # (ego x, ego y, weight)
    gx, gy = ego(*goal)
    goal_distance = math.hypot(gx, gy)
    margin = abs(goal_distance - h)
    if goal_distance > h:  # the relative objective, along the bearing to the goal
        gx = gx / goal_distance * g.relative_goal_fraction * h
        gy = gy / goal_distance * g.relative_goal_fraction * h
    points.append((gx, gy, g.goal_weight))
    for sx, sy in statics:
        points.append((*ego(sx, sy), g.static_weight))
    for x, y, heading, speed, code in ships:
        points.append((*ego(x, y), g.ship_weight))
        for offset, decay in ray_decays(config, code):
            course = math.radians(heading + offset)
            i = 1
            while i * g.prediction_interval <= g.prediction_horizon + 1e-9:
                t = i * g.prediction_interval
                px, py = x + t * speed * math.sin(course), y + t * speed * math.cos(course)
                points.append((*ego(px, py), g.ship_weight * decay**i))
                i += 1

    squares = reference_squares(g)
    weights: dict[tuple[int, int], list[float]] = {(ix, iy): [] for ix, iy, _, _ in squares}
    for ex, ey, w in points:
        distance = math.hypot(ex, ey)
        if distance <= h + EDGE_MARGIN:
            margin = min(margin, boundary_distance(ex, ey, g))
        if distance > h:  # beyond the horizon
            continue
        square = reference_square(ex, ey, g)
        if square in weights:  # a point in no kept cell is ignored
            weights[square].append(w)

    size = config.world.arena_size
    for ix, iy, cx, cy in squares:
        # The centre in the world frame: starboard is (cos ψ, -sin ψ), the bow (sin ψ, cos ψ).
        wx = x0 + cx * cos_h + cy * sin_h
        wy = y0 - cx * sin_h + cy * cos_h
        margin = min(margin, abs(wx), abs(wx - size), abs(wy), abs(wy - size))
        if not (0.0 <= wx <= size and 0.0 <= wy <= size):
            weights[(ix, iy)].append(g.wall_weight)

    values = []
    for ix, iy, _, _ in squares:
        cell = weights[(ix, iy)]
        values.append(sum(cell) / len(cell) if cell else 0.0)
    return values, margin


def _ship(world: World, e: int, j: int) -> dict[str, float]:
    keys = ("x", "y", "heading", "speed")
    return {k: float(getattr(world, k)[e, j]) for k in keys}


def _reference_of(world: World, e: int, j: int, goal, targets, classes: Counter) -> tuple[list[float], float]:
    """The reference grid of moving ship ``j`` of environment ``e`` seeing the moving ships ``targets``; counts
    the COLREG codes of the targets within the horizon in ``classes``."""
    config = world.config
    own = _ship(world, e, j)
    seen = []
    for k in targets:
        target = _ship(world, e, k)
        if config.colreg.colreg_reading == "rules":
            dx, dy = target["x"] - own["x"], target["y"] - own["y"]
            pair = (dx, dy, own["heading"], own["speed"], target["heading"], target["speed"])
            code = int(rules_classes(*(np.array([v]) for v in pair), config.judge)[0])
        else:
            code = colregs.CLASS_NAMES.index(colregs.classify(own, target, config))
        if math.hypot(target["x"] - own["x"], target["y"] - own["y"]) <= config.grid.horizon:
            classes[code] += 1
        seen.append((target["x"], target["y"], target["heading"], target["speed"], code))
    statics = [(float(sx), float(sy)) for sx, sy in zip(world.static_x[e], world.static_y[e], strict=True)]
    return reference_grid(config, (own["x"], own["y"], own["heading"]), goal, statics, seen)


def reference_observe(world: World) -> tuple[np.ndarray, np.ndarray, Counter]:
    """The reference of :meth:`World.observe`, written from its documented conventions.

    An agent observes while alive and in the step its episode ended; the others get all-zero grids. It sees
    every mover, every live agent but itself and, if its episode ended in the last step, the other agents whose
    episode ended then.

    Returns:
        ``(E, A, C)`` grids, the ``(E, A)`` boundary distances (inf for the agents that do not observe) and the
        count of each COLREG code among the pairs within the horizon.
    """
    E, A, N = world.n_envs, world.n_agents, world.n_agents + world.n_movers
    grids = np.zeros((E, A, world.layout.n_cells))
    margins = np.full((E, A), np.inf)
    classes: Counter = Counter()
    for e in range(E):
        for a in range(A):
            ended = bool(world.just_ended[e, a])
            if not (world.alive[e, a] or ended):
                continue
            targets = []
            for k in range(N):
                mover = k >= A
                if k != a and (mover or world.alive[e, k] or (ended and world.just_ended[e, k])):
                    targets.append(k)
            goal = (float(world.goal_x[e, a]), float(world.goal_y[e, a]))
            grids[e, a], margins[e, a] = _reference_of(world, e, a, goal, targets, classes)
    return grids, margins, classes


def reference_observe_movers(world: World) -> tuple[np.ndarray, np.ndarray, Counter]:
    """The reference of :meth:`World.observe_movers`: each policy mover, towards its own goal, sees every other
    mover and every live agent."""
    E, A, N = world.n_envs, world.n_agents, world.n_agents + world.n_movers
    columns = [A + m for m in range(world.n_movers) if world.config.world.mover_behavior == "policy"]
    grids = np.zeros((E, len(columns), world.layout.n_cells))
    margins = np.full((E, len(columns)), np.inf)
    classes: Counter = Counter()
    for e in range(E):
        for p, j in enumerate(columns):
            targets = [k for k in range(N) if k != j and (k >= A or world.alive[e, k])]
            goal = (float(world.mover_goal_x[e, p]), float(world.mover_goal_y[e, p]))
            grids[e, p], margins[e, p] = _reference_of(world, e, j, goal, targets, classes)
    return grids, margins, classes


# ---------------------------------------------------------------------------------------------- random worlds
def scatter(world: World, rng: np.random.Generator) -> None:
    """Put the world in a random state: observers near the walls, goals inside and beyond the horizon, ships
    around the observers (some meeting them head-on, some crossing from their starboard bow), speeds 1-5 m/s,
    and some agents finished or just finished."""
    cfg = world.config
    size, h = cfg.world.arena_size, cfg.grid.horizon
    E, A, N, S = world.n_envs, world.n_agents, world.n_agents + world.n_movers, world.n_static
    rows = np.arange(E)
    x, y = rng.uniform(0.0, size, (E, N)), rng.uniform(0.0, size, (E, N))
    heading, speed = rng.uniform(0.0, 360.0, (E, N)), rng.uniform(1.0, 5.0, (E, N))
    # Observers hugging a wall, within 30 m of it, so that wall cells appear.
    hug = rng.random((E, A)) < 0.4
    gap = rng.uniform(0.0, 30.0, (E, A))
    side = rng.integers(0, 4, (E, A))
    edge = np.where(side % 2 == 0, gap, size - gap)
    x[:, :A] = np.where(hug & (side < 2), edge, x[:, :A])
    y[:, :A] = np.where(hug & (side >= 2), edge, y[:, :A])
    # Most other ships near an earlier agent, a third of them head-on, a third crossing from its starboard bow.
    for j in range(1, N):
        anchor = rng.integers(0, min(j, A), E)
        near = rng.random(E) < 0.7
        ah = heading[rows, anchor]
        kind = rng.integers(0, 3, E)
        head_on, crossing = kind == 0, kind == 1
        offset = np.where(
            head_on, rng.uniform(-50, 50, E), np.where(crossing, rng.uniform(5, 85, E), rng.uniform(-180, 180, E))
        )
        bearing = ah + offset
        course = np.where(
            head_on,
            ah + 180 + rng.uniform(-25, 25, E),
            np.where(crossing, ah - 90 + rng.uniform(-40, 40, E), heading[:, j]),
        )
        r = rng.uniform(5.0, 1.3 * h, E)
        b = np.deg2rad(bearing)
        x[:, j] = np.where(near, x[rows, anchor] + r * np.sin(b), x[:, j])
        y[:, j] = np.where(near, y[rows, anchor] + r * np.cos(b), y[:, j])
        heading[:, j] = np.where(near, np.mod(course, 360.0), heading[:, j])
    world.x, world.y, world.heading, world.speed = x, y, heading, speed
    # Half the goals within the horizon of their agent, the others anywhere in the arena (mostly beyond it).
    close = rng.random((E, A)) < 0.5
    r, b = rng.uniform(0.0, h, (E, A)), rng.uniform(0.0, 2 * np.pi, (E, A))
    world.goal_x = np.where(close, x[:, :A] + r * np.sin(b), rng.uniform(0.0, size, (E, A)))
    world.goal_y = np.where(close, y[:, :A] + r * np.cos(b), rng.uniform(0.0, size, (E, A)))
    P = world.mover_goal_x.shape[1]
    world.mover_goal_x, world.mover_goal_y = rng.uniform(0.0, size, (E, P)), rng.uniform(0.0, size, (E, P))
    sx, sy = rng.uniform(0.0, size, (E, S)), rng.uniform(0.0, size, (E, S))
    if S:  # one static obstacle within the horizon of agent 0
        r, b = rng.uniform(0.0, h, E), rng.uniform(0.0, 2 * np.pi, E)
        sx[:, 0], sy[:, 0] = x[:, 0] + r * np.sin(b), y[:, 0] + r * np.cos(b)
    world.static_x, world.static_y = sx, sy
    status = rng.random((E, A))
    world.alive = status < 0.75
    world.just_ended = (status >= 0.75) & (status < 0.9)


CONFIGS = {
    # The four readings of the paper world, cell mapping × COLREG encoding, each on the same random worlds.
    "paper": {"n_agents": 3},
    "colregs_off": {"n_agents": 3, "colregs": False},
    "nearest": {"n_agents": 3, "cell_mapping": "nearest"},
    "nearest_colregs_off": {"n_agents": 3, "cell_mapping": "nearest", "colregs": False},
    "agents_only": {"n_agents": 4, "n_movers": 0, "n_static": 2},
    # The judge's roles drawn in the grid (beyond the paper).
    "rules": {"n_agents": 3, "colreg_reading": "rules", "stand_on_decay": 0.6},
    # Every number of the grid off its default.
    "other_numbers": {
        "n_agents": 2,
        "n_movers": 4,
        "n_static": 4,
        "arena_size": 300.0,
        "horizon": 100.0,
        "cell_size": 12.5,
        "relative_goal_fraction": 0.7,
        "goal_weight": 0.9,
        "wall_weight": -0.5,
        "static_weight": -0.7,
        "ship_weight": -0.6,
        "prediction_horizon": 26.0,
        "prediction_interval": 4.0,
        "cone_half_angle": 30.0,
        "prediction_decay": 0.9,
        "head_on_port_decay": 0.6,
        "head_on_starboard_decay": 0.95,
        "give_way_decay": 0.97,
    },
}
ENVS, ROUNDS = 60, 2
"""Environments per world and random states per test: over 2,000 observers compared in all, far and near
ships among them, so that the kernel's skipping of the rays out of reach and of the far ships is checked too."""


def compare(got: np.ndarray, want: np.ndarray, margins: np.ndarray) -> tuple[int, float]:
    """Assert the kernel's grids equal the reference's for every observer without an ambiguous point, and the
    all-zero grids of those that do not observe; returns the number of observers compared and the largest
    difference."""
    assert got.dtype == np.float32 and got.shape == want.shape
    silent = np.isinf(margins)
    np.testing.assert_array_equal(got[silent], 0.0)
    clear = margins >= EDGE_MARGIN
    compared = clear & ~silent
    assert compared.sum() >= 0.95 * (~silent).sum()  # few observers have a point on a boundary
    np.testing.assert_allclose(got[compared], want[compared], rtol=0, atol=ATOL)
    return int(compared.sum()), float(np.abs(got[compared] - want[compared]).max())


@pytest.mark.parametrize("name", CONFIGS)
def test_random_worlds_equal_the_reference(name):
    config = EnvConfig.from_flat(**CONFIGS[name])
    world = World(config, ENVS, rng=np.random.default_rng(10))
    world.reset()
    rng = np.random.default_rng(11)
    classes: Counter = Counter()
    walls = 0
    for _ in range(ROUNDS):
        scatter(world, rng)
        got = world.observe()
        want, margins, seen = reference_observe(world)
        compare(got, want, margins)
        classes += seen
        walls += int(np.count_nonzero(np.isclose(want, config.grid.wall_weight)))
    assert walls > 0  # wall cells were drawn
    if world.n_movers:  # every COLREG class was drawn within the horizon
        assert all(classes[code] >= 5 for code in range(len(colregs.CLASS_NAMES))), classes


def test_policy_movers_equal_the_reference():
    config = EnvConfig.from_flat(n_agents=2, n_movers=3, mover_behavior="policy")
    world = World(config, ENVS, rng=np.random.default_rng(12))
    world.reset()
    rng = np.random.default_rng(13)
    for _ in range(ROUNDS):
        scatter(world, rng)
        want, margins, _ = reference_observe_movers(world)
        compare(world.observe_movers(), want, margins)


# ---------------------------------------------------------------------------------------------- edge cases
def test_reference_squares_are_the_kernels_cells():
    for fields in ({}, {"horizon": 100.0, "cell_size": 12.5}, {"horizon": 91.0, "cell_size": 13.0}):
        config = EnvConfig.from_flat(**fields)
        centres = [(cx, cy) for _, _, cx, cy in reference_squares(config.grid)]
        np.testing.assert_array_equal(np.array(centres), GridLayout.from_config(config).centers)
    assert len(reference_squares(GridConfig())) == 208


OWN = (175.0, 175.0, 0.0)  # heading north: the ego offsets are the world offsets, exactly
FAR_GOAL = (175.0 + 100.0, 175.0 - 160.0)  # 188.7 m away: drawn at (31.8, -50.9), in no cell used below


def kernel_grid(config: EnvConfig, own, goal, statics=(), ships=()) -> np.ndarray:
    """One observer's grid from the kernel; ships are ``(x, y, heading, speed, COLREG code)``."""
    ships = np.array(ships, dtype=float).reshape(-1, 5)
    return grid(own, goal, statics, ships[:, :4], classes=ships[:, 4], config=config)


def both(config: EnvConfig, own=OWN, goal=FAR_GOAL, statics=(), ships=()) -> dict[tuple[float, float], float]:
    """The reference grid, checked against the kernel's, as {cell centre: value} of its non-empty cells."""
    want, _ = reference_grid(config, own, goal, statics, ships)
    np.testing.assert_allclose(kernel_grid(config, own, goal, statics, ships), want, rtol=0, atol=ATOL)
    centres = [(cx, cy) for _, _, cx, cy in reference_squares(config.grid)]
    return {c: v for c, v in zip(centres, want, strict=True) if v != 0.0}


def at(ego_x: float, ego_y: float) -> tuple[float, float]:
    """The world position of an ego offset from :data:`OWN`."""
    return OWN[0] + ego_x, OWN[1] + ego_y


RELATIVE_GOAL = (37.5, -52.5)  # the cell of FAR_GOAL's relative objective


def test_points_on_square_edges_fall_in_the_square_they_bound_from_below():
    cells = both(EnvConfig(), statics=[at(0.0, 30.0), at(-15.0, -45.0), at(-90.0, 7.5), at(45.0, 0.0)])
    assert cells == {
        (7.5, 37.5): -0.9,
        (-7.5, -37.5): -0.9,
        (-82.5, 7.5): -0.9,
        (52.5, 7.5): -0.9,
        RELATIVE_GOAL: 1.0,
    }


def test_nearest_mapping_rounds_to_the_nearest_corner_halves_up():
    config = EnvConfig.from_flat(cell_mapping="nearest")
    # (7.5, -7.5) -> corner (15, -15); (-22.5, 37.5) -> (-30, 45); (14, 44) -> (15, 45); (-3, 2) -> (0, 0).
    cells = both(config, statics=[at(7.5, -7.5), at(-22.5, 37.5), at(14.0, 44.0), at(-3.0, 2.0)])
    assert {c: v for c, v in cells.items() if v == -0.9} == {
        (22.5, -7.5): -0.9,
        (-22.5, 52.5): -0.9,
        (22.5, 52.5): -0.9,
        (7.5, 7.5): -0.9,
    }


def test_a_point_at_exactly_the_horizon_counts_and_one_beyond_does_not():
    # (72, 96) and (-96, -72) are 120 m away exactly, (72, 96.5) and (-96.5, -72) just beyond, in the same squares.
    cells = both(EnvConfig(), statics=[at(72.0, 96.0), at(-96.0, -72.0)])
    assert cells == {(67.5, 97.5): -0.9, (-97.5, -67.5): -0.9, RELATIVE_GOAL: 1.0}
    assert both(EnvConfig(), statics=[at(72.0, 96.5), at(-96.5, -72.0)]) == {RELATIVE_GOAL: 1.0}


def test_a_goal_exactly_at_the_horizon_is_drawn_where_it_is():
    assert both(EnvConfig(), goal=at(-72.0, 96.0)) == {(-67.5, 97.5): 1.0}
    # Just beyond: the relative objective at 60 m along the bearing, (-35.85, 48.05).
    assert both(EnvConfig(), goal=at(-72.0, 96.5)) == {(-37.5, 52.5): 1.0}


def test_prediction_points_on_edges_and_at_the_horizon():
    # A ship at (72, 66) heading north at 1 m/s: its centre ray runs through (72, 75) and (72, 90), on row edges,
    # to (72, 96) at 30 s, 120 m away exactly. The port-side ray's last two points, (62.8, 91.4) and (61.7, 94.2),
    # share that square; the starboard-side ray's are beyond x = 75.
    d = 0.85
    cells = both(EnvConfig(), ships=[(*at(72.0, 66.0), 0.0, 1.0, colregs.NONE)])
    last = [-0.8 * d**i for i in (8, 9, 10)] + [-0.8 * d**i for i in (9, 10)]  # centre ray, port-side ray
    assert cells[(67.5, 97.5)] == pytest.approx(sum(last) / 5, abs=1e-12)
    # Below it, [60, 75) × [75, 90): the centre ray's points at 75 ... 87 m (i = 3..7) and the port side's i = 4..8.
    below = [-0.8 * d**i for i in (3, 4, 5, 6, 7)] + [-0.8 * d**i for i in (4, 5, 6, 7, 8)]
    assert cells[(67.5, 82.5)] == pytest.approx(sum(below) / 10, abs=1e-12)


def test_head_on_and_give_way_decays_by_ray():
    # Heading east at 2 m/s with a 90° cone, from (30, 60): the target's starboard side (ψ + 90) is south, its
    # port side north. Head-on: the south ray keeps -0.8 at every point, the north ray fades with 0.7**i.
    config = EnvConfig.from_flat(cone_half_angle=90.0)
    ship = (*at(30.0, 60.0), 90.0, 2.0)
    head_on = both(config, ships=[(*ship, colregs.HEAD_ON)])
    assert head_on[(37.5, 22.5)] == pytest.approx(-0.8, abs=1e-12)  # south points i = 6, 7 (y = 24, 18)
    assert head_on[(37.5, 97.5)] == pytest.approx(-0.8 * (0.7**5 + 0.7**6 + 0.7**7) / 3, abs=1e-12)
    give_way = both(config, ships=[(*ship, colregs.GIVE_WAY)])
    for cell in ((37.5, 97.5), (37.5, 22.5), (97.5, 67.5)):  # the port side, the starboard side, the centre
        assert give_way[cell] == pytest.approx(-0.8, abs=1e-12)
    off = both(EnvConfig.from_flat(cone_half_angle=90.0, colregs=False), ships=[(*ship, colregs.HEAD_ON)])
    assert off == both(config, ships=[(*ship, colregs.NONE)])


def test_a_cell_centre_on_the_wall_is_inside_the_arena():
    # From x = 22.5 heading north, the column of centres at ego x = -22.5 lies on the west wall, x = 0: no wall
    # weight there; the column at -37.5 is outside.
    cells = both(EnvConfig(), own=(22.5, 175.0, 0.0), goal=(22.5 + 100.0, 175.0 - 160.0))
    assert not any(cx == -22.5 for cx, _ in cells)
    assert all(cells.get((-37.5, cy)) == -0.9 for cy in (-97.5, -7.5, 7.5, 97.5))
