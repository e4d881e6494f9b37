"""The ego frame: x to starboard, y ahead, of a ship of nautical heading ψ (clockwise from north).

One transform, used by everything that rotates: the COLREG classes (:mod:`marine_pz.perception.colregs`), the grid
(:mod:`marine_pz.perception.grid`) and the renderer (:mod:`marine_pz.envs.render`). A world-frame offset (x east,
y north) is, in the ego frame, ``(dx·cos ψ − dy·sin ψ, dx·sin ψ + dy·cos ψ)``: starboard = (cos ψ, −sin ψ),
ahead = (sin ψ, cos ψ) in the world frame.

:func:`ego_frame` is the float64 transform; :func:`ego_frame32` is the same transform rounded as the grid
rounds it (each product to float32, then the sum), so that a point's cell is the one a float32 policy input
implies; :func:`world_frame` is the inverse. :func:`to_world` is its array form, for drawing.
"""

from __future__ import annotations

import numpy as np

from marine_pz.core.jit import kernel

__all__ = ["ego_frame", "ego_frame32", "to_world", "world_frame"]

_F32 = np.float32


@kernel
def ego_frame(dx: float, dy: float, cos_h: float, sin_h: float) -> tuple[float, float]:
    """A world-frame offset in the ego frame of a ship with ``cos_h, sin_h`` = cos ψ, sin ψ (float64)."""
    return dx * cos_h - dy * sin_h, dx * sin_h + dy * cos_h


@kernel
def ego_frame32(dx, dy, cos_h, sin_h):
    """:func:`ego_frame` as the grid computes it: ``cos_h, sin_h`` float32 values (as float64), each product
    rounded to float32 before the float64 difference (sum), which is rounded to float32 in turn."""
    return _F32(np.float64(_F32(dx * cos_h)) - dy * sin_h), _F32(np.float64(_F32(dx * sin_h)) + dy * cos_h)


@kernel
def world_frame(ex: float, ey: float, cos_h: float, sin_h: float) -> tuple[float, float]:
    """The inverse of :func:`ego_frame`: an ego-frame offset in the world frame."""
    return ex * cos_h + ey * sin_h, ey * cos_h - ex * sin_h


def to_world(ex: np.ndarray, ey: np.ndarray, heading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`world_frame` over broadcast arrays: ego-frame offsets (m) of ships of ``heading`` (deg) as
    world-frame offsets."""
    psi = np.deg2rad(heading)
    c, s = np.cos(psi), np.sin(psi)
    return ex * c + ey * s, ey * c - ex * s
