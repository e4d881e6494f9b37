"""Training curves (the paper's Fig. 7) from the ``progress.csv`` of training runs (``training/plot.py curve``).

Three panels: the failure rates by type (ship, static, wall collision and timeout, %), the success rate with
the periodic deterministic evaluation's accuracy (and, over episodes, the paper's Table 3 accuracies), and
the mean episode length. Each training value is a rolling mean over the last ``window`` episodes, weighted
by the episodes each update finished (:func:`rolling_mean`); the evaluation points are drawn unsmoothed.

matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

from csv import DictReader
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from marine_pz.eval.figures import save

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "CURVE_COLUMNS",
    "FAILURES",
    "PAPER_TABLE3",
    "X_AXES",
    "batch_episodes",
    "paper_reference",
    "plot_curves",
    "plot_run",
    "read_progress",
    "rolling_mean",
    "run_labels",
    "write_curve",
]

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


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """The columns of a ``progress.csv`` as float arrays (empty or unparsable cells are NaN).

    Raises:
        SystemExit: the file is missing, empty, or has none of the columns ``curve`` plots.
    """
    if not path.is_file():
        raise SystemExit(f"progress CSV not found: {path}")
    with path.open(newline="") as f:
        reader = DictReader(f)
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
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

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


def write_curve(
    csv: list[str],
    out: str | Path = "figures/training_curve.png",
    window: float = 500,
    x: str = "steps",
    logx: bool = False,
    xmax: float | None = None,
) -> Path:
    """``plot.py curve``: read the runs' CSVs, draw Fig. 7, write it as a PNG and print its path.

    Args:
        csv: the runs' ``progress.csv`` paths (one curve each).
        out: the PNG to write (its folder is created).
        window: rolling-mean window in episodes (0: unsmoothed).
        x: the x axis, a key of :data:`X_AXES`: ``steps``, ``episodes`` or ``wall_time``.
        logx: logarithmic x axes.
        xmax: right end of the x axes (None: the data's).

    Returns:
        The PNG's path.
    """
    paths = [Path(p) for p in csv]
    runs = list(zip(run_labels(paths), [read_progress(p) for p in paths], strict=True))
    fig = plot_curves(runs, x, window, logx, xmax)
    return save(fig, Path(out))
