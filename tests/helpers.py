"""Assertions the test modules share (``tests`` is on pytest's ``pythonpath``)."""

import numpy as np
import torch

from marine_pz.core.config import EnvConfig
from marine_pz.perception.grid import GridLayout, build_grids
from marine_pz.rl import PPO, save_checkpoint


def assert_same(a, b):
    """``a`` and ``b`` are equal, recursively through dicts, tuples, lists and arrays (arrays exactly)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def run_ppo(iterations, cfg, checkpoint_at=None, tmp_path=None):
    """``iterations`` PPO iterations of a fresh run; with ``checkpoint_at=i``, the run is saved before
    iteration i, and a new learner loaded from that file does the rest (a killed and resumed run)."""
    ppo = PPO(cfg)
    for i in range(iterations):
        if checkpoint_at is not None and i == checkpoint_at:
            path = save_checkpoint(ppo.state_dict(), tmp_path / "mid.pt")
            ppo = PPO(cfg)
            ppo.load_state_dict(torch.load(path, weights_only=True))
        ppo.iteration()
    return ppo


def grid(own=(175.0, 175.0, 0.0), goal=(175.0, 345.0), statics=(), ships=(), classes=None, config=None):
    """One observer's grid; ships are (x, y, heading, speed) in the world frame."""
    config = config if config is not None else EnvConfig()
    layout = GridLayout.from_config(config)
    ships = np.array(ships, dtype=float).reshape(-1, 4)
    statics = np.array(statics, dtype=float).reshape(-1, 2)
    m = len(ships)
    cls = np.zeros((1, 1, m), np.int8) if classes is None else np.array(classes, np.int8).reshape(1, 1, m)
    return build_grids(
        layout,
        own_x=np.array([[own[0]]]),
        own_y=np.array([[own[1]]]),
        own_heading=np.array([[own[2]]]),
        goal_x=np.array([[goal[0]]]),
        goal_y=np.array([[goal[1]]]),
        static_x=statics[:, 0][None],
        static_y=statics[:, 1][None],
        ship_x=ships[:, 0][None],
        ship_y=ships[:, 1][None],
        ship_heading=ships[:, 2][None],
        ship_speed=ships[:, 3][None],
        ship_visible=np.ones((1, 1, m), bool),
        ship_class=cls,
    )[0, 0]
