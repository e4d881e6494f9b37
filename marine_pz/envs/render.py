"""Rendering in the style of the paper's Fig. 2: the world from above, and one agent's collision grid.

The left panel shows the arena (x east, y north, metres) with its walls, the static obstacles, the moving
ships as triangles pointing along their heading (agents in distinct colours, movers red), every hitbox,
every live agent's goal circle, every moving ship's prediction cone (paper §3.1: rays along ψ and ψ ± the
cone half-angle, as long as the ship runs in ``prediction_horizon`` seconds) and the horizon circle of the
*focus* agent (the first live one). The right panel draws the focus agent's collision grid in its ego frame
(x to starboard, y ahead, so the bow points up): each cell a square coloured by its value, red for danger,
green for the goal.

matplotlib is an optional dependency (``pip install "marine_pz[render]"``), imported only when a function
of this module runs. :func:`draw_world` and :func:`draw_grid` draw onto any matplotlib ``Axes`` and are
meant to be reused by plotting scripts; :class:`Renderer` is what ``MarineParallelEnv.render`` uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from marine_pz.perception.colregs import CLASS_NAMES
from marine_pz.perception.ego import to_world

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from marine_pz.perception.grid import GridLayout
    from marine_pz.world import World

__all__ = [
    "AGENT_COLORS",
    "MOVER_COLOR",
    "RENDER_MODES",
    "Renderer",
    "agent_color",
    "draw_grid",
    "draw_world",
    "draw_world_state",
    "focus_agent",
    "setup_world_axes",
]

RENDER_MODES = ("human", "rgb_array")
AGENT_COLORS = (
    "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:cyan", "tab:brown", "tab:pink", "tab:olive",
)  # fmt: skip
"""Colours of the agents, cycled (no red: red is for movers and danger)."""
MOVER_COLOR = "tab:red"
STATIC_COLOR = "black"
GRID_CMAP = "RdYlGn"
"""Diverging colormap of the grid: red = danger (-1), green = goal (+1)."""
_INSTALL_HINT = 'rendering needs matplotlib: pip install "marine_pz[render]"'
_CLASS_LABELS = {"head_on": "HO", "overtaking": "OT", "give_way": "GW", "stand_on": "SO"}
# Ship outline in body units (x starboard, y ahead) of the hitbox radius: a pointed hull.
_HULL = np.array([[0.0, 0.9], [0.4, 0.1], [0.35, -0.6], [-0.35, -0.6], [-0.4, 0.1]])


def _require_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as err:
        raise ImportError(_INSTALL_HINT) from err


def agent_color(i: int) -> str:
    """The colour of agent ``i`` (cycled through :data:`AGENT_COLORS`)."""
    return AGENT_COLORS[i % len(AGENT_COLORS)]


def focus_agent(world: World, env_index: int = 0) -> int:
    """The agent the renderer follows: the first live agent of the environment, or agent 0 if none is live."""
    live = np.flatnonzero(world.alive[env_index])
    return int(live[0]) if live.size else 0


def _heading_vectors(heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame unit vectors (east, north) of nautical headings (deg, clockwise from north)."""
    psi = np.deg2rad(heading_deg)
    return np.sin(psi), np.cos(psi)


def _hull_polygons(x: np.ndarray, y: np.ndarray, heading_deg: np.ndarray, scale: float) -> np.ndarray:
    """(N, 5, 2) world-frame hull outlines of ships at (x, y) (m) with the given headings (deg)."""
    dx, dy = to_world(_HULL[:, 0] * scale, _HULL[:, 1] * scale, np.asarray(heading_deg)[:, None])  # body -> world
    return np.stack([x[:, None] + dx, y[:, None] + dy], axis=-1)


def setup_world_axes(ax: Axes, world: World, *, legend: bool = True) -> None:
    """Draw the fixed part of the world panel onto ``ax``: arena walls, limits, labels and legend.

    Args:
        ax: the matplotlib axes to draw on.
        world: the world whose arena is drawn.
        legend: add a small legend below the axes.
    """
    _require_matplotlib()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    size = world.config.world.arena_size
    ax.add_patch(Rectangle((0.0, 0.0), size, size, fill=False, edgecolor="0.15", linewidth=2.5, zorder=1))
    margin = 0.04 * size
    ax.set_xlim(-margin, size + margin)
    ax.set_ylim(-margin, size + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)", fontsize=8, labelpad=1)
    ax.set_ylabel("y north (m)", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=7)
    if legend:
        handles = [
            Line2D([], [], marker="^", linestyle="none", color=agent_color(0), label="agent"),
            Line2D([], [], marker="^", linestyle="none", color=MOVER_COLOR, label="mover"),
            Line2D([], [], marker="o", linestyle="none", color=STATIC_COLOR, markersize=4, label="static"),
            Line2D([], [], marker="o", linestyle="none", color=agent_color(0), alpha=0.35, markersize=9,
                   label="goal"),
            Line2D([], [], color="0.3", linewidth=0.8, label="prediction cone"),
            Line2D([], [], color="0.3", linestyle="--", linewidth=1.0, label="horizon"),
        ]  # fmt: skip
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=6, fontsize=6.5, frameon=False,
            handlelength=1.5, columnspacing=1.0, handletextpad=0.4,
        )  # fmt: skip


def draw_world_state(
    ax: Axes,
    world: World,
    env_index: int = 0,
    focus: int | None = None,
    *,
    cones: bool = True,
    horizon: bool = True,
    colregs: bool = True,
) -> list[Any]:
    """Draw the moving part of the world panel (everything but the walls, limits and legend) onto ``ax``.

    See :func:`draw_world` for what is drawn and the arguments.

    Returns:
        The artists added, so that a caller can remove them before drawing the next frame.
    """
    _require_matplotlib()
    from matplotlib.collections import LineCollection, PatchCollection, PolyCollection
    from matplotlib.patches import Circle

    cfg, e = world.config, env_index
    w, g = cfg.world, cfg.grid
    A = world.n_agents
    if not 0 <= e < world.n_envs:
        raise ValueError(f"env_index must be in [0, {world.n_envs}), got {env_index!r}")
    focus = focus_agent(world, e) if focus is None else int(focus)
    if not 0 <= focus < A:
        raise ValueError(f"focus must be an agent index in [0, {A}), got {focus!r}")
    r_hit = w.hitbox_radius
    x, y, heading, speed = world.x[e], world.y[e], world.heading[e], world.speed[e]  # (N,) m, m, deg, m/s
    alive = world.alive[e]
    present = np.concatenate([alive, np.ones(world.n_movers, dtype=bool)])  # (N,) ships still in the world
    colors = [agent_color(i) for i in range(A)] + [MOVER_COLOR] * world.n_movers
    artists: list[Any] = []

    # Hitbox circles of the statics and of the ships still in the world, then the goals of live agents.
    sx, sy = world.static_x[e], world.static_y[e]
    circles = [Circle((px, py), r_hit) for px, py in zip(sx, sy, strict=True)]
    edge = [STATIC_COLOR] * len(circles)
    for j in np.flatnonzero(present):
        circles.append(Circle((x[j], y[j]), r_hit))
        edge.append(colors[j])
    artists.append(
        ax.add_collection(PatchCollection(circles, facecolors="none", edgecolors=edge, linewidths=0.8, alpha=0.6))
    )
    live = np.flatnonzero(alive)
    goals = [Circle((world.goal_x[e, i], world.goal_y[e, i]), w.goal_radius) for i in live]
    goal_colors = [colors[i] for i in live]
    artists.append(ax.add_collection(PatchCollection(goals, facecolors=goal_colors, alpha=0.25, edgecolors="none")))
    artists.append(ax.add_collection(PatchCollection(goals, facecolors="none", edgecolors=goal_colors, linewidths=1.2)))
    starts = np.stack([x[live], y[live]], -1)
    to_goal = np.stack([starts, np.stack([world.goal_x[e, live], world.goal_y[e, live]], -1)], 1)  # (n, 2, 2)
    artists.append(
        ax.add_collection(LineCollection(to_goal, colors=goal_colors, linewidths=0.6, linestyles=":", alpha=0.7))
    )
    artists.append(ax.scatter(sx, sy, s=18, c=STATIC_COLOR, marker="o", zorder=4))

    # Prediction cones (paper §3.1): three rays per moving ship, dots at the prediction times.
    if cones and present.any():
        j = np.flatnonzero(present)
        offsets = np.array([0.0, g.cone_half_angle, -g.cone_half_angle])  # (3,) deg
        ux, uy = _heading_vectors(heading[j, None] + offsets)  # (n, 3)
        length = (speed[j] * g.prediction_horizon)[:, None]  # (n, 1) m
        start = np.broadcast_to(np.stack([x[j], y[j]], -1)[:, None, :], (len(j), 3, 2))
        end = start + np.stack([ux * length, uy * length], -1)
        segs = np.stack([start, end], axis=2).reshape(-1, 2, 2)
        ray_colors = [colors[k] for k in j for _ in range(3)]
        artists.append(ax.add_collection(LineCollection(segs, colors=ray_colors, linewidths=0.8, alpha=0.7, zorder=3)))
        t = g.prediction_interval * np.arange(1, g.n_predictions + 1)  # (P,) s
        dist = speed[j, None, None] * t  # (n, 1, P) m
        px, py = x[j, None, None] + ux[..., None] * dist, y[j, None, None] + uy[..., None] * dist
        dot_colors = [c for c in ray_colors for _ in range(len(t))]
        artists.append(ax.scatter(px.ravel(), py.ravel(), s=2.5, c=dot_colors, alpha=0.7, zorder=3, linewidths=0))

    # Hulls; finished agents (they have left the world but stay where they ended) as grey outlines.
    face = [c if present[k] else "none" for k, c in enumerate(colors)]
    edges = [c if present[k] else "0.6" for k, c in enumerate(colors)]
    hulls = PolyCollection(_hull_polygons(x, y, heading, r_hit), facecolors=face, edgecolors=edges, linewidths=0.7)
    hulls.set_zorder(5)
    artists.append(ax.add_collection(hulls))
    for i in range(A):
        artists.append(
            ax.annotate(
                str(i), (x[i], y[i]), xytext=(6, 6), textcoords="offset points", fontsize=7, color=colors[i],
                alpha=1.0 if alive[i] else 0.4, zorder=6,
            )
        )  # fmt: skip

    if alive.any() and horizon:
        circle = Circle((x[focus], y[focus]), g.horizon, fill=False, edgecolor=colors[focus], linestyle="--")
        artists.append(ax.add_patch(circle))
    if alive.any() and colregs:
        classes = world.classes[e, focus]  # a property that builds the whole (E, A, N) array: read it once
        for j in np.flatnonzero(world.in_horizon[e, focus]):
            label = _CLASS_LABELS.get(CLASS_NAMES[classes[j]])
            if label:
                artists.append(
                    ax.annotate(label, (x[j], y[j]), xytext=(6, -10), textcoords="offset points", fontsize=7,
                                color="0.2", zorder=6)
                )  # fmt: skip
    return artists


def draw_world(
    ax: Axes,
    world: World,
    env_index: int = 0,
    focus: int | None = None,
    *,
    cones: bool = True,
    horizon: bool = True,
    colregs: bool = True,
    legend: bool = True,
) -> None:
    """Draw one environment of a world from above onto ``ax`` (world frame: x east, y north, metres).

    Draws the arena walls, static obstacles (points with their hitbox circles), the moving ships as hulls
    pointing along their heading (agents in :data:`AGENT_COLORS`, movers in :data:`MOVER_COLOR`, finished
    agents as grey outlines) with their hitbox circles, each live agent's goal circle (``goal_radius``, in
    the agent's colour), the prediction cone of each moving ship (rays along ψ and ψ ± ``cone_half_angle``
    of length ``speed · prediction_horizon``, dots at the prediction times, paper §3.1) and the focus
    agent's horizon circle. The axes are not cleared first, so trajectory lines can be added to the same
    ``ax`` (paper Fig. 8).

    Args:
        ax: the matplotlib axes to draw on.
        world: the world to draw.
        env_index: which of the world's E environments to draw.
        focus: the agent whose horizon circle (and COLREG labels) is drawn; the first live agent if None.
        cones: draw the prediction cones.
        horizon: draw the focus agent's horizon circle.
        colregs: label each ship within the focus agent's horizon with its COLREG class for the focus agent
            (HO head-on, OT overtaking, GW give-way, SO stand-on).
        legend: add a small legend below the axes.
    """
    setup_world_axes(ax, world, legend=legend)
    draw_world_state(ax, world, env_index, focus, cones=cones, horizon=horizon, colregs=colregs)


def draw_grid(
    ax: Axes, grid: np.ndarray, layout: GridLayout, horizon: float | None = None, *, colorbar_ax: Axes | None = None
) -> Any:
    """Draw one collision grid in its ego frame onto ``ax`` (x to starboard, y ahead: the bow points up).

    Each cell is a square of ``cell_size`` centred at ``layout.centers[k]``, coloured by ``grid[k]`` with a
    diverging colormap over [-1, 1] (red negative = danger, green positive = goal); the horizon circle and
    an arrow at the origin pointing along the bow are drawn on top. To draw another grid of the same layout
    later, call ``set_array`` on the returned collection.

    Args:
        ax: the matplotlib axes to draw on.
        grid: ``(C,)`` cell values in [-1, 1], in the layout's cell order.
        layout: the grid layout the values belong to.
        horizon: the horizon radius (m); the layout config's ``horizon`` if None.
        colorbar_ax: if given, draw a colorbar into these axes.

    Returns:
        The cells' ``PolyCollection`` (a mappable for a colorbar).
    """
    cells, _ = _draw_grid(ax, grid, layout, horizon, colorbar_ax)
    return cells


def _draw_grid(
    ax: Axes, grid: np.ndarray, layout: GridLayout, horizon: float | None, colorbar_ax: Axes | None
) -> tuple[Any, list[Any]]:
    """:func:`draw_grid`, also returning the artists drawn over the cells (horizon circle, bow arrow)."""
    _require_matplotlib()
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize
    from matplotlib.patches import Circle

    grid = _check_grid(grid, layout)
    half = 0.5 * layout.config.grid.cell_size
    horizon = layout.config.grid.horizon if horizon is None else float(horizon)
    square = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    cells = PolyCollection(
        layout.centers[:, None, :] + square, cmap=GRID_CMAP, norm=Normalize(-1.0, 1.0), edgecolors="0.75",
        linewidths=0.3, zorder=1,
    )  # fmt: skip
    cells.set_array(grid)
    ax.add_collection(cells)
    circle = ax.add_patch(
        Circle((0.0, 0.0), horizon, fill=False, edgecolor="0.2", linestyle="--", linewidth=1.0, zorder=2)
    )
    arrow = ax.annotate(
        "", xy=(0.0, 0.3 * horizon), xytext=(0.0, 0.0),
        arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 1.5, "mutation_scale": 12}, zorder=3,
    )  # fmt: skip
    lim = 1.05 * horizon
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x starboard (m)", fontsize=8, labelpad=1)
    ax.set_ylabel("y ahead (m)", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=7)
    if colorbar_ax is not None:
        bar = ax.figure.colorbar(cells, cax=colorbar_ax)
        bar.set_ticks([-1.0, -0.5, 0.0, 0.5, 1.0])
        bar.ax.tick_params(labelsize=7)
        bar.set_label("danger  \N{LEFTWARDS ARROW}  cell value  \N{RIGHTWARDS ARROW}  goal", fontsize=7)
    return cells, [circle, arrow]


def _check_grid(grid: np.ndarray, layout: GridLayout) -> np.ndarray:
    grid = np.asarray(grid, dtype=np.float64).reshape(-1)
    if grid.shape[0] != layout.n_cells:
        raise ValueError(f"grid must have {layout.n_cells} values (one per cell), got {grid.shape[0]}")
    return grid


class Renderer:
    """Draws a world and its focus agent's collision grid, Fig. 2 style, into one reused figure.

    The axes, walls, legend and colorbar are drawn once; each frame replaces the ships, goals and cones and
    recolours the grid cells. In ``rgb_array`` mode the fixed part is kept as a pixel background and only
    the changing artists are redrawn over it (blitting), which keeps a frame to a few tens of milliseconds.

    Args:
        world: the world to draw (environment ``env_index`` of it).
        mode: ``"rgb_array"`` (:meth:`render` returns an ``(H, W, 3)`` uint8 image; an off-screen Agg
            canvas, no pyplot) or ``"human"`` (an interactive pyplot window, updated and paused ``1/fps``
            seconds per frame; :meth:`render` returns None).
        fps: frames per second of the human mode.
        env_index: which environment of the world to draw.
        figsize: figure size (inches); the image is ``figsize · dpi`` pixels.
        dpi: dots per inch.

    Raises:
        ValueError: an unknown ``mode`` or a non-positive ``fps``.
        ImportError: matplotlib is not installed.
    """

    def __init__(
        self,
        world: World,
        mode: str = "rgb_array",
        fps: float = 10,
        *,
        env_index: int = 0,
        figsize: tuple[float, float] = (10.0, 5.0),
        dpi: int = 100,
    ) -> None:
        if mode not in RENDER_MODES:
            raise ValueError(f"render mode must be one of {RENDER_MODES}, got {mode!r}")
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps!r}")
        _require_matplotlib()
        self.world, self.mode, self.fps, self.env_index = world, mode, float(fps), int(env_index)
        self.figsize, self.dpi = figsize, dpi
        self._fig: Figure | None = None
        self._artists: list[Any] = []
        self._background: Any = None

    def _make_figure(self) -> None:
        if self.mode == "human":
            import matplotlib.pyplot as plt

            fig = plt.figure(figsize=self.figsize, dpi=self.dpi)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            fig = Figure(figsize=self.figsize, dpi=self.dpi)
            FigureCanvasAgg(fig)
        # Fixed positions (world, grid, colorbar): no layout engine to rerun, the same layout every frame.
        self._ax_world = fig.add_axes((0.06, 0.15, 0.41, 0.77))
        self._ax_grid = fig.add_axes((0.55, 0.15, 0.36, 0.77))
        cax = fig.add_axes((0.92, 0.25, 0.012, 0.57))
        setup_world_axes(self._ax_world, self.world)
        n_cells = self.world.layout.n_cells
        self._cells, overlay = _draw_grid(self._ax_grid, np.zeros(n_cells), self.world.layout, None, cax)
        titles = [ax.set_title("", fontsize=9, y=1.01) for ax in (self._ax_world, self._ax_grid)]  # fixed: no auto-move
        self._world_title, self._grid_title = titles
        # Redrawn every frame, in this order, over the fixed background.
        self._changing = [self._cells, *overlay, *titles]
        self._fig, self._artists, self._background = fig, [], None

    def _draw(self, grids: np.ndarray) -> None:
        world, e = self.world, self.env_index
        grids = np.asarray(grids)
        if grids.ndim != 2 or grids.shape[0] != world.n_agents:
            raise ValueError(f"grids must be (n_agents, n_cells) = ({world.n_agents}, C), got {grids.shape}")
        if self._fig is None:
            self._make_figure()
        for artist in self._artists:
            artist.remove()
        focus = focus_agent(world, e)
        self._artists = draw_world_state(self._ax_world, world, e, focus)
        self._cells.set_array(_check_grid(grids[focus], world.layout))
        n_live = int(world.alive[e].sum())
        self._world_title.set_text(f"World, step {int(world.steps[e].max())} ({n_live}/{world.n_agents} agents live)")
        state = "ego frame" if n_live else "finished"
        self._grid_title.set_text(
            f"{world.agent_names[focus]}'s collision grid ({state}, {world.speed[e, focus]:.1f} m/s, "
            f"{world.heading[e, focus]:.0f}\N{DEGREE SIGN})"
        )

    def _blit(self) -> None:
        """Draw the frame onto the Agg canvas: the fixed background once, then only the changing artists."""
        canvas = self._fig.canvas
        changing = sorted(self._artists, key=lambda a: a.get_zorder()) + self._changing
        if self._background is None:
            for artist in changing:
                artist.set_visible(False)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self._fig.bbox)
            for artist in changing:
                artist.set_visible(True)
        canvas.restore_region(self._background)
        for artist in changing:
            self._fig.draw_artist(artist)

    def render(self, grids: np.ndarray) -> np.ndarray | None:
        """Draw the current state of the world and the focus agent's grid.

        Args:
            grids: ``(A, C)`` collision grids of every agent (``World.observe()[env_index]``).

        Returns:
            ``(H, W, 3)`` uint8 RGB image in ``rgb_array`` mode, None in ``human`` mode.
        """
        if self.mode == "human":
            import matplotlib.pyplot as plt

            if self._fig is not None and not plt.fignum_exists(self._fig.number):
                self._fig = None  # the window was closed: open a new one
            first = self._fig is None
            self._draw(grids)
            if first:
                plt.show(block=False)
            self._fig.canvas.draw_idle()
            plt.figure(self._fig.number)
            plt.pause(1.0 / self.fps)
            return None
        self._draw(grids)
        self._blit()
        return np.asarray(self._fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        """Close the figure (and the window in human mode); a later :meth:`render` opens a new one."""
        if self._fig is None:
            return
        if self.mode == "human":
            import matplotlib.pyplot as plt

            plt.close(self._fig)
        else:
            self._fig.clear()
        self._fig, self._artists, self._background = None, [], None
