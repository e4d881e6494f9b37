"""marine_pz.eval.curves and marine_pz.eval.figures: the figure code itself, called from Python."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from marine_pz.eval.curves import batch_episodes, rolling_mean
from marine_pz.eval.figures import play, set_recorded_state


def test_rolling_mean_weights_updates_by_their_episodes():
    values = np.array([0.0, 100.0, np.nan, 50.0])
    weights = np.array([100.0, 300.0, 0.0, 100.0])
    smoothed = rolling_mean(values, weights, window=400)
    np.testing.assert_allclose(smoothed[:2], [0.0, 75.0])  # (0·100 + 100·300) / 400
    assert smoothed[2] == pytest.approx(75.0)  # an update without episodes adds nothing
    assert smoothed[3] == pytest.approx((100 * 300 + 50 * 100) / 400)  # the first update has left the window
    np.testing.assert_array_equal(rolling_mean(values, weights, window=0), values)
    cumulative = {"episodes": np.array([100.0, 400.0, 400.0, 500.0])}
    np.testing.assert_array_equal(batch_episodes(cumulative), weights)


def test_rebuilt_grid_is_the_grid_the_controller_saw():
    from marine_pz.core.config import EnvConfig
    from marine_pz.eval import GoalSeeker

    class Recording(GoalSeeker):
        def reset(self, world):
            self.grids = []

        def actions(self, world, grids):
            self.grids.append(grids.copy())
            return super().actions(world, grids)

    controller = Recording()
    world, records = play(EnvConfig.from_flat(n_movers=3, n_static=3), controller, 2, 7)
    for t in (0, 5, len(controller.grids) - 1):
        np.testing.assert_array_equal(set_recorded_state(world, records, t), controller.grids[t])


def test_the_figure_modules_import_matplotlib_only_to_draw():
    code = (
        "import sys, marine_pz.eval, marine_pz.eval.curves, marine_pz.eval.figures, marine_pz.eval.periodic\n"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
