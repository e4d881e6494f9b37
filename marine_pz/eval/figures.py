"""Figures of played episodes: trajectories with a collision grid (the paper's Fig. 8), the scenario suite
(Fig. 9) and the Imazu situations (``training/plot.py trajectories``, ``scenarios`` and ``imazu``).

The episodes are played with a checkpoint's greedy policy or the goal-seeking baseline and recorded; the
world panels draw every moving ship's whole path (agents in their colours with a large dot at the start and
a cross at the end, movers in red), the goals, the static obstacles with their hitboxes and the walls, and
the ships at one moment, beside the first agent's collision grid at that moment. The grid is not recorded
but rebuilt: the world's ships are set to the recorded state of that step and ``World.observe()`` is called.

matplotlib is imported only when a figure is drawn; torch only when a checkpoint plays.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from marine_pz.world import OUTCOME_NAMES

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from marine_pz.core.config import EnvConfig
    from marine_pz.eval.protocol import EpisodeRecords
    from marine_pz.world import World

__all__ = [
    "draw_trajectories",
    "episode_title",
    "first_classes",
    "make_controller",
    "moment",
    "play",
    "play_scenario",
    "plot_trajectories",
    "save",
    "set_recorded_state",
    "trajectory_legend",
    "write_imazu",
    "write_scenarios",
    "write_trajectories",
]


def save(fig: Figure, out: Path) -> Path:
    """Write ``fig`` as a PNG to ``out`` (creating its folder) and print the path."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    print(out)
    return out


# ---------------------------------------------------------------------------------------------- trajectories
def make_controller(
    checkpoint: str | None, policy: str | None = None, density: int = 3, scenarios: bool = False
) -> tuple[Any, EnvConfig, str]:
    """The controller, the environment config it plays in, and its name.

    A checkpoint plays in the environment it was trained in (agents, COLREG encoding, mover behaviour) at
    ``density``; a baseline in the default environment at ``density``.

    Args:
        checkpoint: a checkpoint of ``training/single_agent.py`` or ``shared_ppo.py``.
        policy: ``"checkpoint"``, ``"goal_seeker"``, or None: the checkpoint when one is given, else the
            goal-seeking baseline (saying so on stderr).
        density: density k: k static obstacles and k movers.
        scenarios: the movers come from the scenarios, whatever drove them in training (else a checkpoint
            trained with policy-driven movers is refused).

    Raises:
        SystemExit: no checkpoint for ``policy="checkpoint"``, a missing or unreadable checkpoint, or one
            trained with policy-driven movers outside ``scenarios``.
    """
    from marine_pz.core.config import EnvConfig
    from marine_pz.eval.protocol import GoalSeeker, PolicyController

    if policy is None and not checkpoint:
        print("no --checkpoint given: playing the goal-seeking baseline", file=sys.stderr)
        policy = "goal_seeker"
    if policy == "goal_seeker":
        return GoalSeeker(), EnvConfig.from_flat(n_movers=density, n_static=density), "goal seeker"
    if not checkpoint:
        raise SystemExit("--checkpoint PATH is required with --policy checkpoint (or use --policy goal_seeker)")
    path = Path(checkpoint)
    if not path.is_file():
        raise SystemExit(f"checkpoint not found: {path}")
    from marine_pz.rl.checkpoint import CheckpointError
    from marine_pz.rl.policy import load_policy
    from marine_pz.rl.ppo import env_config_of
    from marine_pz.rl.train import config_from_checkpoint

    try:
        loaded = load_policy(path)
        config = env_config_of(config_from_checkpoint(str(path)), density)
    except CheckpointError as err:
        raise SystemExit(str(err)) from err
    if config.world.mover_behavior == "policy" and not scenarios:
        raise SystemExit(f"{path} was trained with policy-driven movers, which this plot does not drive")
    return PolicyController(loaded), config, f"{path.parent.name}/{path.name}"


def play(config: EnvConfig, controller: Any, episodes: int, seed: int) -> tuple[World, EpisodeRecords]:
    """Play one recorded episode in each of ``episodes`` environments (the evaluation stream of ``seed``).

    Returns:
        The world (its goals and static obstacles are those of the episodes) and the records.
    """
    from marine_pz.eval.protocol import evaluation_world, run_episodes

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
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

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


def write_trajectories(
    checkpoint: str | None = None,
    policy: str | None = None,
    episodes: int = 2,
    seed: int = 7,
    density: int = 3,
    at: float = 1 / 3,
    cones: bool = False,
    out: str | Path = "figures/trajectories.png",
) -> Path:
    """``plot.py trajectories``: play the episodes, draw Fig. 8, write it as a PNG and print its path.

    Args:
        checkpoint: the checkpoint that plays (see :func:`make_controller`).
        policy: ``"checkpoint"``, ``"goal_seeker"`` or None (the checkpoint when one is given).
        episodes: episodes, one row each, from the evaluation stream of ``seed``.
        seed: seed of the episodes.
        density: density k: k static obstacles and k movers.
        at: moment of the ships and the grid, a fraction of the episode.
        cones: also draw the ships' prediction cones at that moment.
        out: the PNG to write (its folder is created).

    Returns:
        The PNG's path.
    """
    if episodes < 1:
        raise SystemExit(f"--episodes must be positive, got {episodes}")
    if density < 0:
        raise SystemExit(f"--density must be non-negative, got {density}")
    if not 0.0 <= at <= 1.0:
        raise SystemExit(f"--at must be a fraction in [0, 1], got {at}")
    controller, config, name = make_controller(checkpoint, policy, density)
    world, records = play(config, controller, episodes, seed)
    return save(plot_trajectories(world, records, at, name, cones), Path(out))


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


def play_scenario(
    name: str,
    source: Any,
    controller: Any = None,
    base: EnvConfig | None = None,
    *,
    checkpoint: str | None = None,
    policy: str | None = None,
    mover_policy: str | None = None,
    seed: int = 7,
) -> tuple[World, EpisodeRecords]:
    """Play one scenario (a suite name's file, a path or a dict) once; returns the world and its records.

    Args:
        name: the scenario's name (in messages).
        source: the scenario: a path or a dict (:func:`marine_pz.world.scenario.load_scenario`).
        controller: what steers the agents; with ``base`` (the environment config it plays in), from
            ``checkpoint``/``policy`` (:func:`make_controller`) when not given.
        base: the environment config the controller plays in.
        checkpoint: the checkpoint that plays, and drives the ``policy`` movers unless ``mover_policy`` is given
            (or ``policy`` is ``"goal_seeker"``).
        policy: ``"checkpoint"``, ``"goal_seeker"`` or None (the checkpoint when one is given).
        mover_policy: the checkpoint that drives the scenario's ``policy`` movers.
        seed: seed of the world (only random movers draw from it).
    """
    from marine_pz.core.config import EnvConfig
    from marine_pz.eval.protocol import run_episodes
    from marine_pz.rl.policy import PolicyMovers
    from marine_pz.world import World
    from marine_pz.world.scenario import load_scenario

    if controller is None:
        controller, base, _ = make_controller(checkpoint, policy, 0, scenarios=True)
    scenario = load_scenario(source, base)
    config = EnvConfig.from_flat(base=base, **scenario.config_fields())
    movers = None
    if scenario.n_movers and "policy" in scenario.mover_behavior:
        driver = mover_policy or (checkpoint if checkpoint and policy != "goal_seeker" else None)
        if driver is None:
            raise SystemExit(f"scenario {name} has policy movers: pass --mover-policy (or --checkpoint)")
        movers = PolicyMovers(driver)
    world = World(config, 1, rng=np.random.default_rng([seed, 1]), scenario=scenario, traffic=movers)
    world.reset()
    return world, run_episodes(config, controller, record=True, world=world)


def write_scenarios(
    checkpoint: str | None = None,
    policy: str | None = None,
    scenario: list[str] | None = None,
    mover_policy: str | None = None,
    seed: int = 7,
    at: float = 1 / 3,
    cones: bool = False,
    out_dir: str | Path = "figures/scenarios",
) -> list[Path]:
    """``plot.py scenarios``: play every scenario of the suite with the checkpoint, one PNG each.

    Each is drawn as :func:`write_trajectories` draws an episode, with the COLREG class each agent first saw
    each other ship under (:func:`first_classes`) in the title and printed.

    Args:
        checkpoint: the checkpoint that steers every agent (and the ``policy`` movers, unless ``mover_policy``).
        policy: ``"checkpoint"``, ``"goal_seeker"`` or None (the checkpoint when one is given).
        scenario: the scenarios' names (None: the whole suite, ``marine_pz/scenarios/*.json``).
        mover_policy: the checkpoint that drives the scenarios' ``policy`` movers.
        seed: seed (only random movers draw from it).
        at: moment of the ships and the grid, a fraction of the episode.
        cones: also draw the ships' prediction cones at that moment.
        out_dir: the folder of the PNGs (created), ``<name>.png`` each.

    Returns:
        The PNGs' paths.
    """
    from marine_pz.scenarios import list_scenarios, scenario_path

    names = scenario or list_scenarios()
    unknown = sorted(set(names) - set(list_scenarios()))
    if unknown:
        raise SystemExit(f"unknown scenario(s) {unknown}; the suite has {list_scenarios()}")
    if not 0.0 <= at <= 1.0:
        raise SystemExit(f"--at must be a fraction in [0, 1], got {at}")
    controller, base, label = make_controller(checkpoint, policy, 0, scenarios=True)
    paths = []
    for name in names:
        world, records = play_scenario(name, scenario_path(name), controller, base, checkpoint=checkpoint,
                                       policy=policy, mover_policy=mover_policy, seed=seed)  # fmt: skip
        fig = plot_trajectories(world, records, at, label, cones, titles=[name])
        fig.text(0.5, 0.905, first_classes(world, records, range(1)), ha="center", va="center", fontsize=7.5)
        print(f"{name}: {first_classes(world, records)}")
        paths.append(save(fig, Path(out_dir) / f"{name}.png"))
    return paths


def write_imazu(
    checkpoint: str | None = None,
    policy: str | None = None,
    case: list[int] | None = None,
    seed: int = 7,
    out: str | Path = "figures/imazu.png",
) -> Path:
    """``plot.py imazu``: the Imazu (1987) situations played by the checkpoint, one panel per case.

    The checkpoint is the own ship among constant-course targets (as ``evaluate.py --suite imazu``); each
    panel draws every ship's path, the own ship's goal, and in its title the outcome and the COLREG judge's
    verdict on each encounter (SPEC §10).

    Args:
        checkpoint: the checkpoint that steers the own ship.
        policy: ``"checkpoint"``, ``"goal_seeker"`` or None (the checkpoint when one is given).
        case: the case numbers (None: all 22).
        seed: seed (the targets keep their course: nothing draws from it).
        out: the PNG to write (its folder is created).

    Returns:
        The PNG's path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from marine_pz.eval.protocol import judge_records
    from marine_pz.scenarios import IMAZU_CASES, IMAZU_DESCRIPTIONS, imazu

    cases = case or list(IMAZU_CASES)
    unknown = sorted(set(cases) - set(IMAZU_CASES))
    if unknown:
        raise SystemExit(f"unknown Imazu case(s) {unknown}; the cases are 1 to {len(IMAZU_CASES)}")
    controller, base, label = make_controller(checkpoint, policy, 0, scenarios=True)
    cols = min(len(cases), 6)
    rows = -(-len(cases) // cols)
    fig = Figure(figsize=(3.0 * cols, 3.3 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(f"{label}: the Imazu situations, own ship (blue) among constant-course targets (red)", fontsize=11)
    for k, number in enumerate(cases):
        world, records = play_scenario(f"imazu {number}", imazu(number), controller, base, checkpoint=checkpoint,
                                       policy=policy, seed=seed)  # fmt: skip
        ax = fig.add_subplot(rows, cols, k + 1)
        draw_trajectories(ax, world, records, 0, records.steps)
        ax.plot(world.goal_x[0, 0], world.goal_y[0, 0], "*", color="gold", markeredgecolor="black", markersize=11)
        verdicts = [f"{e.other[6:]}:{e.role}{'' if e.compliant else ' ' + ','.join(e.violations)}"
                    for e in judge_records(records, world.config)]  # fmt: skip
        outcome = OUTCOME_NAMES[int(records.outcome[0])]
        title = f"{number}. {IMAZU_DESCRIPTIONS[number]}\n{outcome} in {int(records.steps[0])} steps"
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
    return save(fig, Path(out))
