"""Assertions the test modules share (``tests`` is on pytest's ``pythonpath``)."""

import numpy as np
import torch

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
