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

Only ``head_on`` and ``give_way`` change the grid's weights (see :mod:`marine_pz.perception.grid`).
:func:`classify_pair` is the one implementation (a compiled kernel), :func:`classify_batch` its broadcasting
array form and :func:`classify` the form for one pair of mappings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from marine_pz.core.config import ColregConfig, EnvConfig
from marine_pz.core.jit import DEG, broadcast, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar
from marine_pz.perception.ego import ego_frame

__all__ = [
    "CLASS_NAMES",
    "GIVE_WAY",
    "HEAD_ON",
    "NONE",
    "OVERTAKING",
    "STAND_ON",
    "classify",
    "classify_batch",
    "classify_pair",
    "thresholds",
]

NONE, HEAD_ON, OVERTAKING, GIVE_WAY, STAND_ON = 0, 1, 2, 3, 4
CLASS_NAMES: tuple[str | None, ...] = (None, "head_on", "overtaking", "give_way", "stand_on")
"""Class name of each integer code."""

_EPS = 1e-9
_ANGLE_TOL = 1e-6  # deg
_NEG_SIN_TOL = -math.sin(math.radians(_ANGLE_TOL))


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
    """Classify many (observer, target) pairs at once (:func:`classify_pair` over broadcast arrays).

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
    arrays = broadcast(*(np.asarray(a, dtype=np.float64) for a in (dx, dy, own_heading, own_speed, target_heading,
                                                                 target_speed)))  # fmt: skip
    out = np.empty(arrays[0].shape, np.int8)
    _classify_all(*(a.reshape(-1) for a in arrays), thresholds(cfg, horizon), out.reshape(-1))
    return out


def thresholds(cfg: ColregConfig, horizon: float) -> np.ndarray:
    """The four numbers :func:`classify_pair` takes: the smallest head-on course difference (deg), the cosines
    of the stern sector's edge and of the bow sector's edge, and the horizon (m)."""
    return np.array(
        [
            180.0 - cfg.head_on_tolerance - _ANGLE_TOL,
            math.cos(math.radians(180.0 - 0.5 * cfg.overtaking_sector)),
            math.cos(math.radians(min(cfg.give_way_bearing_max + _ANGLE_TOL, 180.0))),
            horizon,
        ]
    )


@kernel
def classify_pair(dx, dy, cos_h, sin_h, own_heading, own_speed, target_heading, target_speed, head_on_min, stern_cos,
                  bow_cos, horizon):  # fmt: skip
    """The class code of one (observer, target) pair, ``cos_h, sin_h`` the cosine and sine of the observer's
    heading; the thresholds are those of :func:`thresholds`.

    Angles are compared with a tolerance of 1e-6 degrees, so that a boundary (a bearing of exactly 90°, a
    course difference of exactly 160°) is inside its class whatever the rounding of the trigonometry.
    """
    # The target in the observer's ego frame (x to starboard, y ahead) and its course relative to the bow.
    ex, ey = ego_frame(dx, dy, cos_h, sin_h)
    d_psi = wrap180_scalar(target_heading - own_heading)
    if abs(d_psi) >= head_on_min and ey > 0.0:
        return HEAD_ON
    phi = d_psi * DEG
    wx, wy = math.sin(phi), math.cos(phi)  # the target's course, ego frame
    # Comparisons with multiples of r = hypot(ex, ey) go through _exceeds, which needs the hypot only where the
    # answer is not clear from the squares (the same answers).
    # Own ship inside the target's stern sector: the angle between the target's course and the line from
    # the target to the own ship exceeds 180° - sector/2.
    if own_speed > target_speed and _exceeds(ex * wx + ey * wy, -stern_cos, ex, ey):
        return OVERTAKING
    # Course lines: own (0, a) and target (ex, ey) + b·(wx, wy) meet at a = ey - ex·wy/wx, b = -ex/wx
    # (computed as q = ex/wx = -b).
    crossing = abs(wx) > _EPS
    q = ex / (wx if crossing else 1.0)
    a = ey - q * wy
    converge = crossing and a > 0.0 and q <= 0.0 and a <= horizon
    # Target on either bow (|β| <= 90°) on a converging course: starboard (β >= 0) gives way, port stands on.
    # No arctangent: with cos β = ey/r and sin β = ex/r, |β| <= bmax + tol iff ey >= r·cos(bmax + tol), and
    # β >= -tol iff ex >= -r·sin(tol) (every β but those within tol of dead astern).
    bow_converging = converge and not _exceeds(-ey, -bow_cos, ex, ey)  # ey >= r·bow_cos
    if bow_converging and not _exceeds(-ex, -_NEG_SIN_TOL, ex, ey):  # ex >= r·(-sin tol)
        return GIVE_WAY
    overtaken = target_speed > own_speed and _exceeds(-ey, -stern_cos, ex, ey)  # ey < r·stern_cos
    if bow_converging or overtaken:  # converging on the port bow, or overtaken
        return STAND_ON
    return NONE


@kernel
def _exceeds(v, k, ex, ey):
    """``v > k·hypot(ex, ey)`` as float64 evaluates it (the product rounded), deciding from the squares where
    they differ by more than 1e-9 (their rounding is a few 1e-16) and from the hypot itself otherwise."""
    if v <= 0.0 and k >= 0.0:
        return False  # k·r >= 0 >= v
    if v > 0.0 and k <= 0.0:
        return v > k * math.hypot(ex, ey) if k == 0.0 else True  # k·r <= 0 < v (0 at r = 0: decided exactly)
    lhs, rhs = v * v, k * k * (ex * ex + ey * ey)
    if v > 0.0:  # both positive: v > k·r iff v² > k²·r²
        if lhs > rhs * (1.0 + 1e-9):
            return True
        if lhs < rhs * (1.0 - 1e-9):
            return False
    else:  # both negative: v > k·r iff v² < k²·r²
        if lhs < rhs * (1.0 - 1e-9):
            return True
        if lhs > rhs * (1.0 + 1e-9):
            return False
    return v > k * math.hypot(ex, ey)


@kernel
def _classify_all(dx, dy, own_heading, own_speed, target_heading, target_speed, p, out):
    for k in range(dx.size):
        own_rad = own_heading[k] * DEG
        out[k] = classify_pair(dx[k], dy[k], math.cos(own_rad), math.sin(own_rad), own_heading[k], own_speed[k],
                               target_heading[k], target_speed[k], p[0], p[1], p[2], p[3])  # fmt: skip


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
