"""Frame stacking of collision grids: the learner's short-term memory (paper §5.1, SPEC §5); the one stack of
the Gymnasium adapter, the PPO, trained policies and policy-driven traffic."""

from __future__ import annotations

import numpy as np

__all__ = ["FrameStack"]


class FrameStack:
    """The last ``n_frames`` grids of each of R rows, oldest first, zero-padded after a reset.

    The same convention as SuperSuit's ``frame_stack_v1`` on a 1-D observation: the stacked vector is the
    concatenation of the frames, the newest last, and a fresh episode starts from zeros.

    Args:
        n_rows: rows (environment × agent pairs) tracked at once.
        obs_dim: length of one grid (208 by default).
        n_frames: frames per stack (4 in the paper).
    """

    def __init__(self, n_rows: int, obs_dim: int, n_frames: int = 4) -> None:
        if n_frames < 1:
            raise ValueError(f"n_frames must be at least 1, got {n_frames}")
        self.n_frames, self.obs_dim = n_frames, obs_dim
        self.buffer = np.zeros((n_rows, n_frames * obs_dim), dtype=np.float32)  # (R, F·C), oldest first

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Clear the stacks of ``rows`` ((R,) bool mask or indices; all rows if None)."""
        if rows is None:
            self.buffer[:] = 0.0
        else:
            self.buffer[rows] = 0.0

    def push(self, grids: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Append one grid per row (of ``rows``, an index array, or of every row), dropping the oldest; returns
        the stacked ``(R, F·C)`` observations of those rows (the buffer itself when every row is pushed)."""
        c = self.obs_dim
        if rows is None:
            self.buffer[:, :-c] = self.buffer[:, c:]
            self.buffer[:, -c:] = grids
            return self.buffer
        stacks = self.buffer[rows]
        stacks[:, :-c] = stacks[:, c:]
        stacks[:, -c:] = grids
        self.buffer[rows] = stacks
        return stacks

    def add_rows(self, n: int) -> None:
        """Track ``n`` more rows, with empty stacks."""
        self.buffer = np.concatenate([self.buffer, np.zeros((n, self.buffer.shape[1]), np.float32)])
