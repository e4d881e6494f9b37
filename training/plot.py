"""Figures of the paper: training curves (Fig. 7), trajectories with a collision grid (Fig. 8), scenarios (Fig. 9).

    python training/plot.py curve --csv runs/fast_long/progress.csv
    python training/plot.py curve --csv runs/a/progress.csv --csv runs/b/progress.csv --x wall_time
    python training/plot.py curve --csv runs/fast_long/progress.csv --x episodes --logx
    python training/plot.py trajectories --checkpoint runs/fast_long/final.pt --episodes 2 --density 3
    python training/plot.py trajectories --policy goal_seeker --episodes 3
    python training/plot.py scenarios --checkpoint checkpoints/shared_policy.pt
    python training/plot.py imazu --checkpoint checkpoints/shared_policy.pt

``curve`` draws three panels from the ``progress.csv`` of training runs (one row per PPO update): the
failure rates by type (ship, static, wall collision and timeout, %), the success rate with the periodic
deterministic evaluation's accuracy (and, with ``--x episodes``, the paper's Table 3 accuracies), and the
mean episode length. Each training value is a rolling mean over the last ``--window`` episodes (default
500, as the paper), weighted by the episodes each update finished: the update's rates are averaged over
the updates whose episodes fall in the window, each counting as many times as it finished episodes (so
the window is exact to within one update). The evaluation points are drawn as they are, unsmoothed.

``trajectories`` plays ``--episodes`` episodes (one environment each, from the evaluation stream of
``--seed``) with a checkpoint's greedy policy (in the environment it was trained in, at ``--density``), or
the goal-seeking baseline (``--policy goal_seeker``, also the fallback when no ``--checkpoint`` is given),
and draws one row per episode: the world with every moving ship's whole trajectory (agents in their
colours with a large dot at the start and a cross at the end, movers in red, until the episode ends), the
goals, the static obstacles with their hitboxes and the walls, the ships where they are at one moment
(``--at``, a fraction of the episode, default a third of the way; ``--cones`` adds their prediction
cones), and beside it the first agent's collision grid at that same moment. The grid is not recorded but
rebuilt: the world's ships are set to the recorded state of that step and ``World.observe()`` is called.

``scenarios`` plays each scenario of the suite (``marine_pz/scenarios/*.json``, or those named with
``--scenario``) once with the checkpoint steering every agent (and every ``"behavior": "policy"`` mover,
unless ``--mover-policy`` names another checkpoint), and draws it as ``trajectories`` does, with the COLREG
class each agent first saw each other ship under in the title; one PNG per scenario in ``--out-dir``.

``imazu`` plays the 22 situations of Imazu (1987) (``marine_pz.scenarios.imazu``) with the checkpoint as
the own ship among constant-course targets, as ``evaluate.py --suite imazu`` does, and draws them in one
figure: a panel per case with every ship's path, the own ship's goal, and in the title the outcome and the
COLREG judge's verdict on each encounter (SPEC §10).

Each writes its PNG (its folder is created) and prints its path.
"""

from __future__ import annotations

import argparse
import csv
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parent))

from marine_pz.world import OUTCOME_NAMES

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from marine_pz.core.config import EnvConfig
    from marine_pz.eval import EpisodeRecords
    from marine_pz.world import World

FAILURES = [
    ("ship_rate", "ship collision"),
    ("static_rate", "static collision"),
    ("wall_rate", "wall collision"),
    ("timeout_rate", "timeout"),
]
"""The failure columns of ``progress.csv`` and their labels (left panel)."""
FAILURE_COLORS = {"ship_rate": "tab:red", "static_rate": "black", "wall_rate": "tab:brown", "timeout_rate": "tab:gray"}
CURVE_COLUMNS = [c for c, _ in FAILURES] + ["goal_rate", "eval_accuracy", "episode_length"]
"""The columns ``curve`` plots; a CSV must have at least one of them."""
X_AXES = {
    "steps": ("global_step", 1.0, "agent-steps"),
    "episodes": ("episodes", 1.0, "episodes"),
    "wall_time": ("wall_time_s", 1.0 / 60.0, "wall-clock time (min)"),
}
"""``--x`` choice -> (CSV column, scale, axis label)."""
PAPER_TABLE3 = {"episodes": [1e3, 1e4, 1e5, 1e6], "accuracy": [5.4, 38.3, 90.1, 94.69]}
"""The paper's evaluation accuracies (%) after 10^3 ... 10^6 training episodes (Table 3)."""
RUN_STYLES = ["-", "--", ":", "-."]
"""Line styles of the runs in the left panel (colours there are the failure types)."""


# ---------------------------------------------------------------------------------------------- curve
def read_progress(path: Path) -> dict[str, np.ndarray]:
    """The columns of a ``progress.csv`` as float arrays (empty or unparsable cells are NaN).

    Raises:
        SystemExit: the file is missing, empty, or has none of the columns ``curve`` plots.
    """
    if not path.is_file():
        raise SystemExit(f"progress CSV not found: {path}")
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        fields = reader.fieldnames or []
        rows = list(reader)
    if not any(c in fields for c in CURVE_COLUMNS):
        raise SystemExit(f"{path} has none of the expected columns ({', '.join(CURVE_COLUMNS)}); found {fields}")
    if not rows:
        raise SystemExit(f"{path} has a header but no rows")
    return {name: np.array([_to_float(row.get(name)) for row in rows]) for name in fields}


def _to_float(cell: str | None) -> float:
    try:
        return float(cell) if cell not in (None, "") else float("nan")
    except ValueError:
        return float("nan")


def batch_episodes(data: dict[str, np.ndarray]) -> np.ndarray:
    """Episodes finished in each update, from the cumulative ``episodes`` column (1 per row if it is absent)."""
    n_rows = len(next(iter(data.values())))
    if "episodes" not in data or np.isnan(data["episodes"]).all():
        return np.ones(n_rows)
    cumulative = np.maximum.accumulate(np.nan_to_num(data["episodes"], nan=0.0))
    return np.diff(cumulative, prepend=0.0)


def rolling_mean(values: np.ndarray, weights: np.ndarray, window: float) -> np.ndarray:
    """Trailing mean of per-update ``values`` weighted by ``weights`` over the last ``window`` units of weight.

    Row ``i`` averages the rows ``j <= i`` whose weight all lies within the last ``window`` of the
    cumulative weight at ``i`` (at least row ``i`` itself), each weighted by ``weights[j]``; NaN values
    count with weight 0, and a row with no weight in its window is NaN.

    Args:
        values: ``(R,)`` per-update values (a rate or a mean length).
        weights: ``(R,)`` episodes behind each value.
        window: the window, in units of weight (episodes); 0 gives the values as they are.
    """
    w = np.where(np.isnan(values), 0.0, weights)
    before = np.concatenate([[0.0], np.cumsum(w)])  # before[j]: weight of the rows before j
    sums = np.concatenate([[0.0], np.cumsum(np.where(w > 0, values, 0.0) * w)])
    end = np.arange(1, len(values) + 1)
    start = np.minimum(np.searchsorted(before, before[end] - window, side="left"), end - 1)
    total = before[end] - before[start]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (sums[end] - sums[start]) / total, np.nan)


def run_labels(paths: list[Path]) -> list[str]:
    """A label per CSV: its folder's name, or its whole path where two folders share a name."""
    names = [p.resolve().parent.name or str(p) for p in paths]
    return [str(p) if names.count(n) > 1 else n for p, n in zip(paths, names, strict=True)]


def plot_curves(
    runs: list[tuple[str, dict[str, np.ndarray]]], x_axis: str, window: float, logx: bool, xmax: float | None
) -> Figure:
    """The Fig. 7 figure: failure rates, success rate with evaluations, and episode length, per run.

    Args:
        runs: (label, columns of its ``progress.csv``) per run.
        x_axis: a key of :data:`X_AXES`.
        window: rolling-mean window in episodes (0: unsmoothed).
        logx: logarithmic x axes.
        xmax: right end of the x axes (None: the data's).
    """
    fig = Figure(figsize=(15.0, 4.6), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    if logx:
        for ax in axes:
            ax.set_xscale("log")
    for k, (label, data) in enumerate(runs):
        plot_run(axes, k, label if len(runs) > 1 else "", data, x_axis, window)
    if xmax is not None:
        for ax in axes:
            ax.set_xlim(right=xmax)
    if x_axis == "episodes":
        paper_reference(axes[1])
    smoothing = f"rolling mean over {window:g} episodes" if window > 0 else "per update, unsmoothed"
    xlabel = X_AXES[x_axis][2]
    _style_axes(axes[0], xlabel, "episodes (%)", f"Failures by type ({smoothing})")
    _style_axes(axes[1], xlabel, "episodes reaching the goal (%)", "Success rate")
    _style_axes(axes[2], xlabel, "time steps", "Mean episode length")
    axes[0].set_ylim(bottom=0.0)
    axes[1].set_ylim(0.0, 100.0)
    axes[2].set_ylim(bottom=0.0)
    axes[0].legend(fontsize=7, loc="best")
    axes[1].legend(fontsize=7, loc="upper left")
    if len(runs) > 1:
        axes[2].legend(fontsize=7, loc="best")
    return fig


def plot_run(axes: Any, k: int, label: str, data: dict[str, np.ndarray], x_axis: str, window: float) -> None:
    """Draw run number ``k`` onto the three panels (``label`` prefixes its legend entries; empty: none)."""
    column, scale, _ = X_AXES[x_axis]
    if column not in data:
        raise SystemExit(f"run {label or 'the CSV'!r} has no {column!r} column for --x {x_axis}")
    ax_fail, ax_goal, ax_len = axes
    x, weights = data[column] * scale, batch_episodes(data)
    color, style = f"C{k}", RUN_STYLES[k % len(RUN_STYLES)]
    prefix = f"{label}: " if label else ""
    for name, text in FAILURES:
        if name in data:
            y = rolling_mean(data[name], weights, window)
            ax_fail.plot(x, y, style, color=FAILURE_COLORS[name], linewidth=1.2, label=prefix + text)
    if "goal_rate" in data:
        y = rolling_mean(data["goal_rate"], weights, window)
        ax_goal.plot(x, y, color=color, linewidth=1.4, label=prefix + "success (training)")
    done = ~np.isnan(data["eval_accuracy"]) if "eval_accuracy" in data else np.zeros(len(x), bool)
    if done.any():
        y = data["eval_accuracy"][done]
        ax_goal.plot(
            x[done],
            y,
            "o--",
            color=color,
            markersize=6,
            markeredgecolor="white",
            linewidth=0.9,
            zorder=5,
            label=prefix + "evaluation (greedy)",
        )
    if "episode_length" in data:
        ax_len.plot(x, rolling_mean(data["episode_length"], weights, window), color=color, linewidth=1.4, label=label)


def paper_reference(ax: Axes) -> None:
    """Overlay the paper's Table 3 accuracies, without widening the x axis past the data (or ``--xmax``)."""
    ax.autoscale_view()
    ax.set_xlim(ax.get_xlim())  # freeze the x axis: points past it are left out
    ep, acc = np.array(PAPER_TABLE3["episodes"]), np.array(PAPER_TABLE3["accuracy"])
    shown = ep <= ax.get_xlim()[1]
    ax.plot(ep[shown], acc[shown], "*", color="black", markersize=10, label="paper, Table 3 (evaluation)")
    for e, a in zip(ep[shown], acc[shown], strict=True):
        ax.annotate(f"{a:g}%", (e, a), xytext=(5, -3), textcoords="offset points", fontsize=7)


def _style_axes(ax: Axes, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def cmd_curve(args: argparse.Namespace) -> Path:
    """``curve``: read the CSVs, draw Fig. 7 and write it."""
    paths = [Path(p) for p in args.csv]
    runs = list(zip(run_labels(paths), [read_progress(p) for p in paths], strict=True))
    fig = plot_curves(runs, args.x, args.window, args.logx, args.xmax)
    return save(fig, Path(args.out))


# ---------------------------------------------------------------------------------------------- trajectories
def make_controller(args: argparse.Namespace, scenarios: bool = False) -> tuple[Any, EnvConfig, str]:
    """The controller, the environment config it plays in, and its name, from ``--policy``/``--checkpoint``.

    A checkpoint plays in the environment it was trained in (agents, COLREG encoding, mover behaviour) at
    ``--density``; a baseline in the default environment at ``--density``. With ``scenarios`` the movers
    come from the scenarios, whatever drove them in training.
    """
    from marine_pz.core.config import EnvConfig
    from marine_pz.eval import GoalSeeker, PolicyController

    if args.policy is None and not args.checkpoint:
        print("no --checkpoint given: playing the goal-seeking baseline", file=sys.stderr)
        args.policy = "goal_seeker"
    if args.policy == "goal_seeker":
        return GoalSeeker(), EnvConfig.from_flat(n_movers=args.density, n_static=args.density), "goal seeker"
    if not args.checkpoint:
        raise SystemExit("--checkpoint PATH is required with --policy checkpoint (or use --policy goal_seeker)")
    path = Path(args.checkpoint)
    if not path.is_file():
        raise SystemExit(f"checkpoint not found: {path}")
    from common import config_from_checkpoint

    from marine_pz.rl.checkpoint import CheckpointError
    from marine_pz.rl.policy import load_policy
    from marine_pz.rl.ppo import env_config_of

    try:
        policy = load_policy(path)
        config = env_config_of(config_from_checkpoint(str(path)), args.density)
    except CheckpointError as err:
        raise SystemExit(str(err)) from err
    if config.world.mover_behavior == "policy" and not scenarios:
        raise SystemExit(f"{path} was trained with policy-driven movers, which this plot does not drive")
    return PolicyController(policy), config, f"{path.parent.name}/{path.name}"


def play(config: EnvConfig, controller: Any, episodes: int, seed: int) -> tuple[World, EpisodeRecords]:
    """Play one recorded episode in each of ``episodes`` environments (the evaluation stream of ``seed``).

    Returns:
        The world (its goals and static obstacles are those of the episodes) and the records.
    """
    from marine_pz.eval import evaluation_world, run_episodes

    world = evaluation_world(config, episodes, seed)
    records = run_episodes(config, controller, record=True, world=world)
    return world, records


def set_recorded_state(world: World, records: EpisodeRecords, step: int) -> np.ndarray:
    """Put the world's ships where they were at ``step`` of the records; returns the ``(E, A, C)`` grids then."""
    state = records.trajectories[step]
    world.x, world.y = state[..., 0].copy(), state[..., 1].copy()
    world.heading, world.speed = state[..., 2].copy(), state[..., 3].copy()
    world.alive = records.alive[step].copy()
    world.just_ended = np.zeros_like(world.alive)  # no final grids of the episode's last step
    return world.observe()


def _break_wraps(xy: np.ndarray, size: float) -> np.ndarray:
    """``(T, 2)`` positions with a NaN row inserted wherever a mover wrapped round the arena's edge."""
    jumps = np.flatnonzero(np.abs(np.diff(xy, axis=0)).max(axis=1) > 0.5 * size) + 1
    return np.insert(xy, jumps, np.nan, axis=0)


def draw_trajectories(ax: Axes, world: World, records: EpisodeRecords, env: int, lengths: np.ndarray) -> None:
    """Every moving ship's path in environment ``env``: agents to their end, movers until the last agent ended."""
    from marine_pz.envs.render import MOVER_COLOR, agent_color

    A, size = world.n_agents, world.config.world.arena_size
    traj = np.stack([s[env, :, :2] for s in records.trajectories[: int(lengths.max()) + 1]])  # (T+1, N, 2)
    for j in range(A, traj.shape[1]):
        path = _break_wraps(traj[:, j], size)
        ax.plot(path[:, 0], path[:, 1], color=MOVER_COLOR, linewidth=0.9, alpha=0.55, zorder=2)
        ax.plot(*path[0], "o", color=MOVER_COLOR, markersize=3.5, alpha=0.7, zorder=2)
    for i in range(A):
        path = traj[: int(lengths[i]) + 1, i]
        color = agent_color(i)
        ax.plot(path[:, 0], path[:, 1], color=color, linewidth=1.6, zorder=4)
        ax.plot(*path[0], "o", color=color, markersize=8, zorder=4)
        ax.plot(*path[-1], "X", color=color, markeredgecolor="white", markersize=8, zorder=6)


def trajectory_legend(fig: Any) -> None:
    """One legend for all rows: what the lines, markers and shapes of the world panels are."""
    from matplotlib.lines import Line2D

    from marine_pz.envs.render import MOVER_COLOR, STATIC_COLOR, agent_color

    handles = [
        Line2D([], [], color=agent_color(0), linewidth=1.6, marker="o", markevery=[0], label="agent path, start"),
        Line2D([], [], color=agent_color(0), marker="X", linestyle="none", markersize=8, label="agent end"),
        Line2D(
            [],
            [],
            color=MOVER_COLOR,
            linewidth=0.9,
            alpha=0.6,
            marker="o",
            markersize=3.5,
            markevery=[0],
            label="mover path, start",
        ),
        Line2D([], [], marker="^", linestyle="none", color=MOVER_COLOR, label="ship at the grid's moment"),
        Line2D([], [], marker="o", linestyle="none", color=STATIC_COLOR, markersize=4, label="static (hitbox)"),
        Line2D([], [], marker="o", linestyle="none", color=agent_color(0), alpha=0.35, markersize=10, label="goal"),
        Line2D([], [], color="0.3", linestyle="--", linewidth=1.0, label="grid horizon"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7.5, frameon=False)


def moment(length: int, at: float) -> int:
    """The step at fraction ``at`` of an episode of ``length`` steps, while the agent is still live."""
    return int(min(max(round(at * length), 0), length - 1))


def episode_title(outcomes: np.ndarray, lengths: np.ndarray, index: int) -> str:
    """``Episode 1: goal after 57 steps`` (one entry per agent when there are several)."""
    parts = [f"{OUTCOME_NAMES[o]} after {n} steps" for o, n in zip(outcomes, lengths, strict=True)]
    if len(parts) == 1:
        return f"Episode {index + 1}: {parts[0]}"
    return f"Episode {index + 1}: " + "; ".join(f"ship_{i} {p}" for i, p in enumerate(parts))


def plot_trajectories(
    world: World, records: EpisodeRecords, at: float, name: str, cones: bool = False, titles: list[str] | None = None
) -> Figure:
    """The Fig. 8 figure: per episode, the world with every path and, beside it, the first agent's grid.

    Args:
        world: the world the episodes were played in (one environment per episode).
        records: the recorded episodes.
        at: the moment of the ships and the grid, a fraction of the first agent's episode.
        name: what played (in the row titles).
        cones: draw the ships' prediction cones at that moment too.
        titles: a title per episode instead of ``Episode k: ...`` (the outcomes follow it).
    """
    from marine_pz.envs.render import draw_grid, draw_world

    E, A = world.n_envs, world.n_agents
    outcomes, lengths = records.outcome.reshape(E, A), records.steps.reshape(E, A)
    fig = Figure(figsize=(10.5, 4.9 * E + 0.4), dpi=100)
    FigureCanvasAgg(fig)
    rows = np.atleast_1d(fig.subfigures(E, 1))
    for e, sub in enumerate(rows):
        t = moment(int(lengths[e, 0]), at)
        grids = set_recorded_state(world, records, t)
        ax_world, ax_grid, cax = sub.subplots(1, 3, gridspec_kw={"width_ratios": [1.0, 1.0, 0.04]})
        sub.subplots_adjust(left=0.07, right=0.92, bottom=0.14 if e == E - 1 else 0.08, top=0.86, wspace=0.28)
        draw_world(ax_world, world, e, focus=0, cones=cones, legend=False)
        draw_trajectories(ax_world, world, records, e, lengths[e])
        draw_grid(ax_grid, grids[e, 0], world.layout, colorbar_ax=cax)
        ax_world.set_title(f"paths; ships at step {t}", fontsize=9)
        ax_grid.set_title(f"{world.agent_names[0]}'s collision grid at step {t} (bow up)", fontsize=9)
        title = episode_title(outcomes[e], lengths[e], e)
        if titles is not None:
            title = titles[e] + ": " + title.split(": ", 1)[1]
        sub.suptitle(textwrap.fill(title + f"  ({name})", 110), fontsize=11, fontweight="bold")
    trajectory_legend(fig)
    return fig


def cmd_trajectories(args: argparse.Namespace) -> Path:
    """``trajectories``: play the episodes, draw Fig. 8 and write it."""
    if args.episodes < 1:
        raise SystemExit(f"--episodes must be positive, got {args.episodes}")
    if args.density < 0:
        raise SystemExit(f"--density must be non-negative, got {args.density}")
    if not 0.0 <= args.at <= 1.0:
        raise SystemExit(f"--at must be a fraction in [0, 1], got {args.at}")
    controller, config, name = make_controller(args)
    world, records = play(config, controller, args.episodes, args.seed)
    return save(plot_trajectories(world, records, args.at, name, args.cones), Path(args.out))


# ---------------------------------------------------------------------------------------------- scenarios
def first_classes(world: World, records: EpisodeRecords, agents: range | None = None) -> str:
    """``ship_0 head_on to mover_0; ...``: the COLREG class each agent first saw each other ship under within
    its horizon (environment 0)."""
    from marine_pz.perception.colregs import CLASS_NAMES

    A, horizon = world.n_agents, world.config.grid.horizon
    seen: dict[tuple[int, int], str] = {}
    for state, classes, alive in zip(records.trajectories, records.classes, records.alive, strict=True):
        xy = state[0, :, :2]
        near = np.hypot(*(xy[:A, None, :] - xy[None, :, :]).transpose(2, 0, 1)) <= horizon  # (A, N)
        for a, j in zip(*np.nonzero((classes[0] != 0) & near & alive[0][:, None]), strict=True):
            if agents is None or a in agents:
                seen.setdefault((int(a), int(j)), CLASS_NAMES[classes[0, a, j]])
    names = world.ship_names
    return "; ".join(f"{names[a]} {c} to {names[j]}" for (a, j), c in sorted(seen.items())) or "no encounter"


def play_scenario(args: argparse.Namespace, name: str, source: Any, controller: Any = None, base: Any = None):
    """Play one scenario (a suite name's file, a path or a dict) once; returns the world and its records.

    ``controller`` and ``base`` (the environment config it plays in) come from ``--checkpoint``/``--policy``
    when not given. ``policy`` movers are driven by ``--mover-policy``, else by ``--checkpoint``.
    """
    from marine_pz.core.config import EnvConfig
    from marine_pz.eval import run_episodes
    from marine_pz.rl.policy import PolicyMovers
    from marine_pz.world import World
    from marine_pz.world.scenario import load_scenario

    if controller is None:
        args.density = 0
        controller, base, _ = make_controller(args, scenarios=True)
    scenario = load_scenario(source, base)
    config = EnvConfig.from_flat(base=base, **scenario.config_fields())
    movers = None
    if scenario.n_movers and "policy" in scenario.mover_behavior:
        driver = args.mover_policy or (args.checkpoint if args.policy != "goal_seeker" else None)
        if driver is None:
            raise SystemExit(f"scenario {name} has policy movers: pass --mover-policy (or --checkpoint)")
        movers = PolicyMovers(driver)
    world = World(config, 1, rng=np.random.default_rng([args.seed, 1]), scenario=scenario, traffic=movers)
    world.reset()
    return world, run_episodes(config, controller, record=True, world=world)


def cmd_scenarios(args: argparse.Namespace) -> list[Path]:
    """``scenarios``: play every scenario of the suite with the checkpoint, one PNG each."""
    from marine_pz.scenarios import list_scenarios, scenario_path

    names = args.scenario or list_scenarios()
    unknown = sorted(set(names) - set(list_scenarios()))
    if unknown:
        raise SystemExit(f"unknown scenario(s) {unknown}; the suite has {list_scenarios()}")
    if not 0.0 <= args.at <= 1.0:
        raise SystemExit(f"--at must be a fraction in [0, 1], got {args.at}")
    args.density = 0
    controller, base, label = make_controller(args, scenarios=True)
    paths = []
    for name in names:
        world, records = play_scenario(args, name, scenario_path(name), controller, base)
        fig = plot_trajectories(world, records, args.at, label, args.cones, titles=[name])
        fig.text(0.5, 0.905, first_classes(world, records, range(1)), ha="center", va="center", fontsize=7.5)
        print(f"{name}: {first_classes(world, records)}")
        paths.append(save(fig, Path(args.out_dir) / f"{name}.png"))
    return paths


def cmd_imazu(args: argparse.Namespace) -> Path:
    """``imazu``: the Imazu situations played by the checkpoint, one panel per case."""
    from marine_pz.eval import judge_records
    from marine_pz.scenarios import IMAZU_CASES, IMAZU_DESCRIPTIONS, imazu

    cases = args.case or list(IMAZU_CASES)
    unknown = sorted(set(cases) - set(IMAZU_CASES))
    if unknown:
        raise SystemExit(f"unknown Imazu case(s) {unknown}; the cases are 1 to {len(IMAZU_CASES)}")
    args.density, args.mover_policy = 0, None
    controller, base, label = make_controller(args, scenarios=True)
    cols = min(len(cases), 6)
    rows = -(-len(cases) // cols)
    fig = Figure(figsize=(3.0 * cols, 3.3 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(f"{label}: the Imazu situations, own ship (blue) among constant-course targets (red)", fontsize=11)
    for k, case in enumerate(cases):
        world, records = play_scenario(args, f"imazu {case}", imazu(case), controller, base)
        ax = fig.add_subplot(rows, cols, k + 1)
        draw_trajectories(ax, world, records, 0, records.steps)
        ax.plot(world.goal_x[0, 0], world.goal_y[0, 0], "*", color="gold", markeredgecolor="black", markersize=11)
        verdicts = [f"{e.other[6:]}:{e.role}{'' if e.compliant else ' ' + ','.join(e.violations)}"
                    for e in judge_records(records, world.config)]  # fmt: skip
        outcome = OUTCOME_NAMES[int(records.outcome[0])]
        title = f"{case}. {IMAZU_DESCRIPTIONS[case]}\n{outcome} in {int(records.steps[0])} steps"
        ax.set_title(title, fontsize=7.5)
        ax.text(
            0.02,
            0.02,
            textwrap.fill("; ".join(verdicts) or "no encounter", 48),
            transform=ax.transAxes,
            fontsize=5.5,
            va="bottom",
            color="darkred" if any("," in v or " " in v for v in verdicts) else "k",
        )
        size = world.config.world.arena_size
        ax.set_xlim(0, size), ax.set_ylim(0, size), ax.set_aspect("equal"), ax.tick_params(labelsize=6)
    return save(fig, Path(args.out))


# ---------------------------------------------------------------------------------------------- CLI
def save(fig: Figure, out: Path) -> Path:
    """Write ``fig`` as a PNG to ``out`` (creating its folder) and print the path."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    print(out)
    return out


def add_curve(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "curve",
        help="training curves of progress.csv files (paper Fig. 7)",
        description="Failure rates, success rate and episode length over training (paper Fig. 7).",
    )
    p.add_argument("--csv", action="append", required=True, help="a run's progress.csv (repeat for several runs)")
    p.add_argument("--out", default="figures/training_curve.png", help="PNG to write")
    p.add_argument("--window", type=float, default=500, help="rolling-mean window in episodes (0: unsmoothed)")
    p.add_argument("--x", choices=sorted(X_AXES), default="steps", help="x axis: agent-steps, episodes or minutes")
    p.add_argument("--logx", action="store_true", help="logarithmic x axis")
    p.add_argument("--xmax", type=float, default=None, help="cut the x axis here (the paper's lower row: 50000)")
    p.set_defaults(func=cmd_curve)


def add_trajectories(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "trajectories",
        help="example episodes with a collision grid (paper Fig. 8)",
        description="Paths of example episodes and the agent's collision grid (paper Fig. 8).",
    )
    p.add_argument("--checkpoint", help="a checkpoint of training/single_agent.py or shared_ppo.py")
    p.add_argument(
        "--policy",
        choices=["checkpoint", "goal_seeker"],
        default=None,
        help="play the checkpoint (default when one is given) or the goal-seeking baseline",
    )
    p.add_argument("--episodes", type=int, default=2, help="episodes, one row each")
    p.add_argument("--seed", type=int, default=7, help="seed of the episodes (evaluation stream)")
    p.add_argument("--density", type=int, default=3, help="density k: k static obstacles and k movers")
    p.add_argument("--at", type=float, default=1 / 3, help="moment of the ships and the grid, fraction of the episode")
    p.add_argument("--cones", action="store_true", help="also draw the ships' prediction cones at that moment")
    p.add_argument("--out", default="figures/trajectories.png", help="PNG to write")
    p.set_defaults(func=cmd_trajectories)


def add_policy_arguments(p: argparse.ArgumentParser) -> None:
    """``--checkpoint`` and ``--policy``: what plays the scenarios."""
    p.add_argument("--checkpoint", help="a checkpoint of training/shared_ppo.py or single_agent.py")
    p.add_argument("--policy", choices=["checkpoint", "goal_seeker"], default=None,
                   help="play the checkpoint (default when one is given) or the goal-seeking baseline")  # fmt: skip


def add_scenarios(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scenarios",
        help="the scenario suite played by a checkpoint (paper Fig. 9)",
        description="Each scenario of marine_pz/scenarios played once by a checkpoint, one PNG each (paper Fig. 9).",
    )
    add_policy_arguments(p)
    p.add_argument("--scenario", action="append", help="a scenario name (repeat; default: the whole suite)")
    p.add_argument("--mover-policy", help="checkpoint for the scenarios' policy movers (default: --checkpoint)")
    p.add_argument("--seed", type=int, default=7, help="seed (only random movers draw from it)")
    p.add_argument("--at", type=float, default=1 / 3, help="moment of the ships and the grid, fraction of the episode")
    p.add_argument("--cones", action="store_true", help="also draw the ships' prediction cones at that moment")
    p.add_argument("--out-dir", default="figures/scenarios", help="folder of the PNGs (one per scenario)")
    p.set_defaults(func=cmd_scenarios)


def add_imazu(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "imazu",
        help="the Imazu (1987) situations played by a checkpoint, judged",
        description="Imazu's 22 situations with the checkpoint as the own ship, the COLREG judge's verdicts.",
    )
    add_policy_arguments(p)
    p.add_argument("--case", type=int, action="append", help="a case number (repeat; default: all 22)")
    p.add_argument("--seed", type=int, default=7, help="seed (the targets keep their course: nothing draws from it)")
    p.add_argument("--out", default="figures/imazu.png", help="PNG to write")
    p.set_defaults(func=cmd_imazu)


SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [add_curve, add_trajectories, add_scenarios,
                                                                   add_imazu]  # fmt: skip
"""Each adds one subcommand (its parser, with ``func`` the function that runs it)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> Path:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    main()
