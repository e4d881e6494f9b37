"""COLREG encounter classification (paper §3.2, Fig. 3; SPEC §6) — the analogue of a road regulation module.

An encounter is classified from the *observer's* point of view, with these quantities:

- ``Δψ`` = target heading − own heading, wrapped to (-180, 180] (deg);
- ``β`` = relative bearing of the target, clockwise from the own bow, in (-180, 180] (starboard positive);
- "ahead" = in the observer's front half-plane (ego y > 0).

Classes, tested in this order:

1. ``head_on`` (Rule 14): ``|Δψ| >= 180 - head_on_tolerance`` and the target ahead;
2. ``overtaking`` (Rule 13): the own ship is inside the target's stern sector (more than 22.5° abaft its
   beam) and faster than the target;
3. ``give_way`` (Rule 15): target on the starboard bow, ``β ∈ [0, 90]``, and the courses converge: the two
   straight courses intersect at a point within the horizon that both ships are heading towards;
4. ``stand_on`` (Rule 17): port-side crossing (``β ∈ [-90, 0)``, courses converging) or being overtaken
   (the target inside the own stern sector and faster);
5. ``None``: no risk.

Only ``head_on`` and ``give_way`` change the grid's weights (see :mod:`marine_pz.core.grid`).
:func:`classify_batch` is the one implementation; :func:`classify` applies it to a batch of one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from marine_pz.core.config import ColregConfig, EnvConfig

__all__ = [
    "CLASS_NAMES",
    "GIVE_WAY",
    "HEAD_ON",
    "NONE",
    "OVERTAKING",
    "STAND_ON",
    "classify",
    "classify_batch",
    "wrap180",
]

NONE, HEAD_ON, OVERTAKING, GIVE_WAY, STAND_ON = 0, 1, 2, 3, 4
CLASS_NAMES: tuple[str | None, ...] = (None, "head_on", "overtaking", "give_way", "stand_on")
"""Class name of each integer code."""

_EPS = 1e-9
_ANGLE_TOL = 1e-6  # deg
_NEG_SIN_TOL = -math.sin(math.radians(_ANGLE_TOL))


def wrap180(angle: np.ndarray) -> np.ndarray:
    """Wrap angles (deg) to (-180, 180]."""
    return 180.0 - np.mod(180.0 - angle, 360.0)


def classify_batch(
    dx: np.ndarray,
    dy: np.ndarray,
    own_heading: np.ndarray,
    own_speed: np.ndarray,
    target_heading: np.ndarray,
    target_speed: np.ndarray,
    cfg: ColregConfig,
    horizon: float,
) -> np.ndarray:
    """Classify many (observer, target) pairs at once.

    All arrays broadcast together, e.g. ``(E, A, N)`` pairs of E environments × A observers × N targets.
    Angles are compared with a tolerance of 1e-6 degrees, so that a boundary (a bearing of exactly 90°, a
    course difference of exactly 160°) is inside its class whatever the rounding of the trigonometry.

    Args:
        dx, dy: target position minus own position, world frame (m).
        own_heading, target_heading: nautical headings (deg).
        own_speed, target_speed: speeds (m/s).
        cfg: COLREG thresholds.
        horizon: the observation horizon (m); a crossing point beyond it is no risk.

    Returns:
        int8 codes (``NONE``, ``HEAD_ON``, ``OVERTAKING``, ``GIVE_WAY``, ``STAND_ON``), the broadcast shape.
    """
    # The target in the observer's ego frame (x to starboard, y ahead) and its course relative to the bow.
    own_rad = np.deg2rad(own_heading)
    cos_h, sin_h = np.cos(own_rad), np.sin(own_rad)
    ex = dx * cos_h - dy * sin_h
    ey = dx * sin_h + dy * cos_h
    d_psi = wrap180(target_heading - own_heading)
    phi = np.deg2rad(d_psi)
    wx, wy = np.sin(phi), np.cos(phi)  # the target's course, ego frame
    r = np.hypot(ex, ey)
    stern_cos = math.cos(math.radians(180.0 - 0.5 * cfg.overtaking_sector))  # cos of the stern sector's edge

    head_on = (np.abs(d_psi) >= 180.0 - cfg.head_on_tolerance - _ANGLE_TOL) & (ey > 0.0)
    # Own ship inside the target's stern sector: the angle between the target's course and the line from
    # the target to the own ship exceeds 180° - sector/2.
    stern_r = stern_cos * r
    overtaking = (ex * wx + ey * wy > -stern_r) & (own_speed > target_speed)
    overtaken = (ey < stern_r) & (target_speed > own_speed)

    # Course lines: own (0, a) and target (ex, ey) + b·(wx, wy) meet at a = ey - ex·wy/wx, b = -ex/wx
    # (computed as q = ex/wx = -b).
    crossing = np.abs(wx) > _EPS
    q = ex / np.where(crossing, wx, 1.0)
    a = ey - q * wy
    converge = crossing & (a > 0.0) & (q <= 0.0) & (a <= horizon)

    # Target on either bow (|β| <= 90°) on a converging course: starboard (β >= 0) gives way, port stands on.
    # No arctangent: with cos β = ey/r and sin β = ex/r, |β| <= bmax + tol iff ey >= r·cos(bmax + tol), and
    # β >= -tol iff ex >= -r·sin(tol) (every β but those within tol of dead astern).
    bow_cos = math.cos(math.radians(min(cfg.give_way_bearing_max + _ANGLE_TOL, 180.0)))
    bow_converging = (ey >= r * bow_cos) & converge
    starboard = ex >= r * _NEG_SIN_TOL
    give_way = starboard & bow_converging
    stand_on = np.greater(bow_converging, starboard) | overtaken  # converging on the port bow, or overtaken

    code = np.where(stand_on, np.int8(STAND_ON), np.int8(NONE))
    code = np.where(give_way, np.int8(GIVE_WAY), code)
    code = np.where(overtaking, np.int8(OVERTAKING), code)
    return np.where(head_on, np.int8(HEAD_ON), code)


def classify(own: Mapping[str, float], target: Mapping[str, float], config: EnvConfig | None = None) -> str | None:
    """Classify one encounter from ``own``'s point of view.

    Args:
        own: mapping with ``x``, ``y`` (m), ``heading`` (nautical deg) and ``speed`` (m/s).
        target: the same keys for the other ship.
        config: the environment config (COLREG thresholds and horizon); defaults if None.

    Returns:
        ``"head_on"``, ``"overtaking"``, ``"give_way"``, ``"stand_on"`` or ``None``.
    """
    config = config if config is not None else EnvConfig()
    keys = ("x", "y", "heading", "speed")
    for name, ship in (("own", own), ("target", target)):
        missing = [k for k in keys if k not in ship]
        if missing:
            raise ValueError(f"{name} is missing {', '.join(missing)}")
    o = {k: np.asarray([float(own[k])]) for k in keys}
    t = {k: np.asarray([float(target[k])]) for k in keys}
    code = classify_batch(
        t["x"] - o["x"],
        t["y"] - o["y"],
        o["heading"],
        o["speed"],
        t["heading"],
        t["speed"],
        config.colreg,
        config.grid.horizon,
    )[0]
    return CLASS_NAMES[int(code)]
