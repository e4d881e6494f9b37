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

    Args:
        dx, dy: target position minus own position, world frame (m).
        own_heading, target_heading: nautical headings (deg).
        own_speed, target_speed: speeds (m/s).
        cfg: COLREG thresholds.
        horizon: the observation horizon (m); a crossing point beyond it is no risk.

    Returns:
        int8 codes (``NONE``, ``HEAD_ON``, ``OVERTAKING``, ``GIVE_WAY``, ``STAND_ON``), the broadcast shape.
    """
    own_rad = np.deg2rad(own_heading)
    tgt_rad = np.deg2rad(target_heading)
    ux, uy = np.sin(own_rad), np.cos(own_rad)  # own course, unit vector
    wx, wy = np.sin(tgt_rad), np.cos(tgt_rad)  # target course, unit vector

    bearing = np.rad2deg(np.arctan2(dx, dy))  # true bearing of the target from the observer
    beta = wrap180(bearing - own_heading)
    beta_from_target = wrap180(bearing + 180.0 - target_heading)  # own ship as the target sees it
    d_psi = wrap180(target_heading - own_heading)
    ahead = dx * ux + dy * uy > 0.0  # ego y > 0
    stern_limit = 180.0 - 0.5 * cfg.overtaking_sector

    head_on = (np.abs(d_psi) >= 180.0 - cfg.head_on_tolerance) & ahead
    overtaking = (np.abs(beta_from_target) > stern_limit) & (own_speed > target_speed)
    overtaken = (np.abs(beta) > stern_limit) & (target_speed > own_speed)

    # Intersection of the two course lines: own + a·u = target + b·w.
    cross_uw = ux * wy - uy * wx
    safe = np.where(np.abs(cross_uw) > _EPS, cross_uw, 1.0)
    a = (dx * wy - dy * wx) / safe  # distance along the own course (m)
    b = (dx * uy - dy * ux) / safe  # distance along the target course (m)
    converge = (np.abs(cross_uw) > _EPS) & (a > 0.0) & (b >= 0.0) & (a <= horizon)

    starboard_bow = (beta >= 0.0) & (beta <= cfg.give_way_bearing_max)
    port_bow = (beta < 0.0) & (beta >= -cfg.give_way_bearing_max)
    give_way = starboard_bow & converge
    stand_on = (port_bow & converge) | overtaken

    return np.select(
        [head_on, overtaking, give_way, stand_on],
        [HEAD_ON, OVERTAKING, GIVE_WAY, STAND_ON],
        default=NONE,
    ).astype(np.int8)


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
