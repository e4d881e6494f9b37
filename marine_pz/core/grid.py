"""The collision grid (paper §3.1, Algorithms 1-3; SPEC §5) and its COLREG weighting (paper §3.2, Fig. 4).

The grid is a set of ``cell_size`` squares ``[i, i+d) × [j, j+d)`` in the observer's ego frame (x to
starboard, y ahead), ``i, j ∈ {-r_h, -r_h + d, ...} < r_h``, kept when the square's centre lies strictly
inside the horizon circle: 208 cells by default, ordered as Algorithm 1's loops (outer i = x, inner j = y).

Every observed item contributes weighted points; a cell's value is the mean of the weights that fall in it
(0 for an empty cell). Only points at distance <= horizon count; a point in no kept cell is ignored.

- goal: ``goal_weight`` at its position, or at ``relative_goal_fraction · horizon`` along its bearing when it
  lies beyond the horizon (the paper's relative objective);
- walls: one ``wall_weight`` in every cell whose centre lies outside the arena;
- static obstacles: ``static_weight`` at their positions;
- other ships: ``ship_weight`` at their position, and the prediction cone: straight-line positions after
  n = interval, 2·interval, ... <= prediction_horizon seconds along three courses (ψ, ψ + cone, ψ - cone),
  the i-th point of a ray (i = 1, 2, ...) weighing ``ship_weight · f(i)``. By default ``f(i) = decay**i``;
  with the COLREG encoding on, a ``head_on`` target's rays use ``decay**i`` (centre),
  ``head_on_port_decay**i`` (its port side, ψ - cone) and ``head_on_starboard_decay**i`` (its starboard
  side, ψ + cone), and a ``give_way`` target's three rays ``give_way_decay**i``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from marine_pz.core import colregs as colreg_codes
from marine_pz.core.config import EnvConfig

__all__ = ["GridLayout", "build_grids", "cell_centers"]


def cell_centers(config: EnvConfig | None = None) -> np.ndarray:
    """Centres of the kept grid cells, ego frame, in Algorithm 1 order.

    Args:
        config: environment config (horizon, cell size); defaults if None.

    Returns:
        ``(C, 2)`` float64 array of (x starboard, y ahead) in metres; C = 208 by default.
    """
    return GridLayout.from_config(config if config is not None else EnvConfig()).centers.copy()


@dataclass(frozen=True, eq=False)
class GridLayout:
    """Everything about the grid that is fixed for a config, computed once (the paper's "Grid Dict")."""

    config: EnvConfig
    centers: np.ndarray
    """(C, 2) float64, ego-frame cell centres (m)."""
    lookup: np.ndarray
    """((n+1)² + 1,) int64, flat square index (ix·(n+1) + iy) -> cell index, or C (dump) outside the circle."""
    ray_offsets: np.ndarray
    """(3,) float64, course offsets of the centre, starboard-side and port-side rays (deg)."""
    prediction_times: np.ndarray
    """(P,) float64, prediction times n = 3, 6, ..., 30 (s)."""
    ray_weights: np.ndarray
    """(5, 3, P) float32, prediction-point weights per COLREG class code, ray and point."""

    @property
    def n_cells(self) -> int:
        return len(self.centers)

    @property
    def centers_f32(self) -> tuple[np.ndarray, np.ndarray]:
        """The cell centres' x and y as float32 arrays (for the wall test)."""
        return self._centers_f32

    @property
    def prediction_times_f32(self) -> np.ndarray:
        """(1, P, 1, 1, 1) float32 prediction times (s), shaped for the (ray, time, E, A, M) layout."""
        return self._times_f32

    @property
    def ray_weights_by_ray(self) -> np.ndarray:
        """(3, P, 5) float32: ``ray_weights`` with the class code last, for gathering by pair class."""
        return self._weights_by_ray

    def workspace(self, E: int, A: int, S: int, M: int) -> _Workspace:
        """The reusable buffers of :func:`build_grids` for these sizes (the last few sizes are kept)."""
        key = (E, A, S, M)
        cache = self._workspaces
        if key not in cache:
            if len(cache) >= 4:
                cache.pop(next(iter(cache)))
            cache[key] = _Workspace(self, E, A, S, M)
        return cache[key]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_workspaces", {})
        object.__setattr__(self, "ray_offsets_4d", self.ray_offsets.reshape(3, 1, 1, 1))
        dump = np.full_like(self.lookup, self.n_cells)
        object.__setattr__(self, "_lookup_within", np.concatenate([dump, self.lookup]))
        object.__setattr__(self, "_centers_f32", tuple(self.centers.T.astype(np.float32)))
        object.__setattr__(self, "_times_f32", self.prediction_times.astype(np.float32).reshape(1, -1, 1, 1, 1))
        object.__setattr__(self, "_weights_by_ray", np.ascontiguousarray(self.ray_weights.transpose(1, 2, 0)))

    @classmethod
    def from_config(cls, config: EnvConfig) -> GridLayout:
        g = config.grid
        n = g.cells_per_side
        corners = -g.horizon + g.cell_size * np.arange(n)
        ci, cj = np.meshgrid(corners, corners, indexing="ij")  # outer loop i (x), inner loop j (y)
        centre = np.stack([ci.ravel(), cj.ravel()], axis=-1) + 0.5 * g.cell_size
        kept = np.hypot(centre[:, 0], centre[:, 1]) < g.horizon  # Algorithm 1: strictly inside
        n_kept = int(kept.sum())
        # Square (ix, iy) -> cell, padded by one row and column (points exactly on the far edge) and one
        # final entry; every square outside the circle maps to the dump bin n_kept.
        lookup = np.full((n + 1) * (n + 1) + 1, n_kept, dtype=np.int64)
        ix, iy = np.divmod(np.arange(n * n), n)
        lookup[(ix * (n + 1) + iy)[kept]] = np.arange(n_kept)

        times = g.prediction_interval * np.arange(1, g.n_predictions + 1)
        i = np.arange(1, g.n_predictions + 1, dtype=np.float64)
        c = config.colreg
        default = (g.prediction_decay, g.prediction_decay, g.prediction_decay)
        decays = {code: default for code in range(len(colreg_codes.CLASS_NAMES))}
        if c.colregs:
            # Ray order: centre, target's starboard side (ψ + cone), target's port side (ψ - cone).
            decays[colreg_codes.HEAD_ON] = (g.prediction_decay, c.head_on_starboard_decay, c.head_on_port_decay)
            decays[colreg_codes.GIVE_WAY] = (c.give_way_decay,) * 3
        table = np.array([[np.power(d, i) for d in decays[code]] for code in sorted(decays)])
        return cls(
            config=config,
            centers=centre[kept].copy(),
            lookup=lookup,
            ray_offsets=np.array([0.0, g.cone_half_angle, -g.cone_half_angle]),
            prediction_times=times,
            ray_weights=(g.ship_weight * table).astype(np.float32),
        )

    def cell_index(self, ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
        """Cell index of ego-frame points (m); ``n_cells`` (the dump bin) where a point is beyond the horizon
        or falls in no kept cell."""
        ex, ey = np.asarray(ex, dtype=np.float32), np.asarray(ey, dtype=np.float32)
        out = np.empty(ex.shape, dtype=np.int64)
        self._cell_index_into(ex.ravel(), ey.ravel(), out.reshape(-1), _Scratch(ex.size))
        return out

    def _cell_index_into(self, ex: np.ndarray, ey: np.ndarray, out: np.ndarray, tmp: _Scratch) -> None:
        """:meth:`cell_index` of 1-D float32 points into ``out`` (int64), with scratch buffers ``tmp``."""
        g = self.config.grid
        h, d = np.float32(g.horizon), np.float32(g.cell_size)
        u, v, r2, within, iu, iv = tmp.u, tmp.v, tmp.r2, tmp.within, tmp.iu, tmp.iv
        np.multiply(ex, ex, out=r2)
        np.multiply(ey, ey, out=u)
        r2 += u
        np.less_equal(r2, h * h, out=within)
        if g.cell_mapping == "floor":
            np.add(ex, h, out=u)
            np.add(ey, h, out=v)
            u /= d
            v /= d
        else:  # Algorithm 3: sign(m) · closestMultiple(|m|, d) is the lower corner of the cell.
            for src, dst in ((ex, u), (ey, v)):
                np.abs(src, out=dst)
                dst /= d
                dst += np.float32(0.5)
                np.floor(dst, out=dst)
                dst *= np.sign(src)
                dst += h / d
        # Within the horizon u, v are in [0, n], where truncation is floor; the lookup is (n+1)² wide.
        # Clamping keeps far points' indices in range; the second half of ``lookup_within`` is the lookup
        # of points within the horizon, the first half sends every other point to the dump bin.
        n = np.float32(g.cells_per_side)
        for w in (u, v):
            np.maximum(w, np.float32(0.0), out=w)
            np.minimum(w, n, out=w)
        np.copyto(iu, u, casting="unsafe")
        np.copyto(iv, v, casting="unsafe")
        iu *= self.side
        iu += iv
        iu += within * self.lookup.size
        self._lookup_within.take(iu, out=out, mode="clip")

    @property
    def side(self) -> int:
        """Rows of the padded square lookup (cells_per_side + 1)."""
        return self.config.grid.cells_per_side + 1


def _to_ego(dx: np.ndarray, dy: np.ndarray, cos_h: np.ndarray, sin_h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World offsets -> float32 ego frame of an observer with heading ψ (cos_h, sin_h broadcast to dx)."""
    dx, dy = dx.astype(np.float32), dy.astype(np.float32)
    return dx * cos_h - dy * sin_h, dx * sin_h + dy * cos_h


_FAR = np.float32(1e6)  # where unseen points are moved, far beyond any horizon


def build_grids(
    layout: GridLayout,
    *,
    own_x: np.ndarray,
    own_y: np.ndarray,
    own_heading: np.ndarray,
    goal_x: np.ndarray,
    goal_y: np.ndarray,
    static_x: np.ndarray,
    static_y: np.ndarray,
    ship_x: np.ndarray,
    ship_y: np.ndarray,
    ship_heading: np.ndarray,
    ship_speed: np.ndarray,
    ship_visible: np.ndarray,
    ship_class: np.ndarray,
    observer_active: np.ndarray | None = None,
) -> np.ndarray:
    """Build the collision grids of A observers in each of E environments in one call.

    Args:
        layout: the grid layout of the config.
        own_x, own_y, own_heading: ``(E, A)`` observer positions (m) and headings (deg).
        goal_x, goal_y: ``(E, A)`` each observer's goal (m).
        static_x, static_y: ``(E, S)`` static obstacles (m).
        ship_x, ship_y, ship_heading, ship_speed: ``(E, M)`` moving ships (m, deg, m/s).
        ship_visible: ``(E, A, M)`` bool, which ships each observer sees (False for itself and for ships that
            have left the world).
        ship_class: ``(E, A, M)`` int8 COLREG codes of each pair (see :mod:`marine_pz.core.colregs`).
        observer_active: ``(E, A)`` bool; inactive observers get an all-zero grid. All active if None.

    Returns:
        ``(E, A, C)`` float32 grids, cell values in [-1, 1].
    """
    cfg = layout.config
    g = cfg.grid
    E, A = own_x.shape
    S, M = static_x.shape[1], ship_x.shape[1]
    C = layout.n_cells
    ws = layout.workspace(E, A, S, M)
    psi = np.deg2rad(own_heading)[..., None]  # (E, A, 1)
    cos_h, sin_h = np.cos(psi).astype(np.float32), np.sin(psi).astype(np.float32)
    ox, oy = own_x[..., None], own_y[..., None]

    # Every single point, in the ego frame: the goal, the static obstacles and the other ships (E, A, 1+S+M).
    ex, ey = _to_ego(
        np.concatenate([goal_x[..., None] - ox, static_x[:, None, :] - ox, ship_x[:, None, :] - ox], axis=-1),
        np.concatenate([goal_y[..., None] - oy, static_y[:, None, :] - oy, ship_y[:, None, :] - oy], axis=-1),
        cos_h,
        sin_h,
    )
    # A goal beyond the horizon is drawn at the relative objective, along its bearing.
    dist = np.hypot(ex[..., :1], ey[..., :1])
    scale = np.where(dist > g.horizon, np.float32(g.relative_goal_fraction * g.horizon) / dist, np.float32(1.0))
    ex[..., :1] *= scale
    ey[..., :1] *= scale
    mx, my = ex[..., 1 + S :], ey[..., 1 + S :]  # views: the ships
    # Unseen ships, and everything of an inactive observer, are moved far beyond the horizon.
    np.copyto(mx, _FAR, where=~ship_visible)
    if observer_active is not None:
        np.copyto(ex, _FAR, where=~observer_active[..., None])

    # The flat point arrays: the single points, then the prediction cones laid out (3 rays, P times, E, A, M)
    # so that numpy's inner loops run over the long E·A·M axis (the order of the points does not matter to
    # the per-cell means).
    n0 = E * A * (1 + S + M)
    px, py = ws.ex[n0:].reshape(ws.pred_shape), ws.ey[n0:].reshape(ws.pred_shape)
    ws.ex[:n0], ws.ey[:n0] = ex.ravel(), ey.ravel()
    course = np.deg2rad(ship_heading[None, :, None, :] - own_heading[None, ..., None] + layout.ray_offsets_4d)
    speed = ship_speed[None, :, None, :].astype(np.float32)
    vx = (speed * np.sin(course).astype(np.float32))[:, None]  # (3, 1, E, A, M) m/s, ego frame
    vy = (speed * np.cos(course).astype(np.float32))[:, None]
    np.multiply(layout.prediction_times_f32, vx, out=px)
    np.multiply(layout.prediction_times_f32, vy, out=py)
    px += mx
    py += my
    weights = ws.weights
    layout.ray_weights_by_ray.take(ship_class, axis=2, out=weights[n0:].reshape(ws.pred_shape))
    ex, ey = ws.ex, ws.ey

    layout._cell_index_into(ex, ey, ws.flat, ws.scratch)
    ws.flat += ws.owner
    bins = E * A * (C + 1)  # one dump bin per observer
    sums = np.bincount(ws.flat, weights=weights, minlength=bins).reshape(E, A, C + 1)[..., :C]
    counts = np.bincount(ws.flat, minlength=bins).reshape(E, A, C + 1)[..., :C]

    # Walls: one weight in each cell whose centre lies outside the arena. The centre's world offset is
    # (rx, ry) = cx·starboard + cy·bow, starboard = (cos ψ, -sin ψ), bow = (sin ψ, cos ψ).
    cx, cy = layout.centers_f32
    rx, ry, tmp, wall, out_y = ws.rx, ws.ry, ws.tmp, ws.wall, ws.wall_y
    size = cfg.world.arena_size
    oxf, oyf = ox.astype(np.float32), oy.astype(np.float32)
    np.multiply(cx, cos_h, out=rx)
    np.multiply(cy, sin_h, out=tmp)
    rx += tmp
    np.multiply(cy, cos_h, out=ry)
    np.multiply(cx, sin_h, out=tmp)
    ry -= tmp
    np.less(rx, -oxf, out=wall)
    wall |= np.greater(rx, size - oxf, out=out_y)
    wall |= np.less(ry, -oyf, out=out_y)
    wall |= np.greater(ry, size - oyf, out=out_y)
    if observer_active is not None:
        wall &= observer_active[..., None]

    grid = np.multiply(wall, np.float32(g.wall_weight), dtype=np.float32)
    grid += sums
    n = np.add(counts, wall, out=ws.counts, casting="unsafe")
    np.maximum(n, np.float32(1.0), out=n)
    grid /= n
    return grid


class _Scratch:
    """Scratch buffers of :meth:`GridLayout._cell_index_into` for K points."""

    def __init__(self, k: int) -> None:
        self.u, self.v, self.r2 = (np.empty(k, np.float32) for _ in range(3))
        self.iu, self.iv = np.empty(k, np.intp), np.empty(k, np.intp)
        self.within = np.empty(k, bool)


class _Workspace:
    """Buffers and shape-dependent constants of :func:`build_grids`, reused from step to step: fresh large
    temporaries every step would cost page faults that take as long as the arithmetic."""

    def __init__(self, layout: GridLayout, E: int, A: int, S: int, M: int) -> None:
        g, C = layout.config.grid, layout.n_cells
        P = g.n_predictions
        n0 = E * A * (1 + S + M)
        K = n0 + E * A * M * 3 * P  # points per call
        self.pred_shape = (3, P, E, A, M)
        self.ex, self.ey, self.weights = (np.empty(K, np.float32) for _ in range(3))
        self.flat = np.empty(K, np.int64)
        self.scratch = _Scratch(K)
        base = np.arange(E * A, dtype=np.int64).reshape(E, A, 1) * (C + 1)  # each observer's first bin
        self.owner = np.concatenate(
            [np.broadcast_to(base, (E, A, 1 + S + M)).ravel(), np.broadcast_to(base, self.pred_shape).ravel()]
        )
        single = np.concatenate(
            [np.full(k, w, np.float32) for k, w in ((1, g.goal_weight), (S, g.static_weight), (M, g.ship_weight))]
        )
        self.weights[:n0] = np.tile(single, E * A)
        self.rx, self.ry, self.tmp, self.counts = (np.empty((E, A, C), np.float32) for _ in range(4))
        self.wall, self.wall_y = np.empty((E, A, C), bool), np.empty((E, A, C), bool)
