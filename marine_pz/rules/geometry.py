"""The geometry of an encounter (SPEC §10): per (own A, other B) pair, the distance, TCPA, DCPA, the bearings
β (of B from A's bow) and α (of A from B's bow), the role of A and the risk of collision (Rule 7). The
definitions are in :mod:`marine_pz.rules`'s docstring; the encounter state
(:mod:`marine_pz.rules.encounters`), the fair starts of the world and the grid's rules reading
(:mod:`marine_pz.perception.rules_reading`) all use these kernels. The scalar kernels are the one
implementation; the array forms loop over them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.core.jit import DEG, broadcast, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar

__all__ = [
    "CROSSING",
    "GIVE_WAY",
    "HEAD_ON",
    "KEEPS_CLEAR",
    "OVERTAKEN",
    "OVERTAKING",
    "ROLE_NAMES",
    "ROLE_OF_CODE",
    "SITUATION_OF_CODE",
    "STANDS_ON",
    "at_risk",
    "closing",
    "closing_of",
    "closing_quantities",
    "floats",
    "is_at_risk",
    "pair_geometry",
    "pair_quantities",
    "pair_step",
    "pair_step_of",
    "role_codes",
    "role_of",
]

# Role codes: 0 no encounter, then the five cases of SPEC §10 in their test order.
OVERTAKING, OVERTAKEN, HEAD_ON, GIVE_WAY, CROSSING = 1, 2, 3, 4, 5

ROLE_NAMES = ("give_way", "stand_on", "head_on", "overtaking")
"""The four roles an own ship can have in an encounter."""
ROLE_OF_CODE = (None, "overtaking", "stand_on", "head_on", "give_way", "stand_on")
"""The role name of each role code (a ``stand_on`` ship is overtaken or crossed)."""
SITUATION_OF_CODE = (None, "overtaking", "overtaking", "head_on", "crossing", "crossing")
"""The situation of each role code."""
KEEPS_CLEAR = np.array([False, True, False, True, True, False])
"""The role codes with a duty to keep out of the way (overtaking, head-on, give-way), by code."""
STANDS_ON = np.array([False, False, True, False, False, True])
"""The role codes of a stand-on ship (being overtaken, crossing stand-on), by code."""


def role_codes(beta: np.ndarray, alpha: np.ndarray, cfg: JudgeConfig) -> np.ndarray:
    """The role code of A for each pair from the bearings (SPEC §10, in its test order): :func:`role_of` over
    broadcast arrays."""
    beta, alpha = broadcast(np.asarray(beta, dtype=np.float64), np.asarray(alpha, dtype=np.float64))
    out = np.empty(beta.shape, np.int8)
    _roles(beta.reshape(-1), alpha.reshape(-1), cfg.head_on_sector, cfg.abaft_beam, out.reshape(-1))
    return out


@kernel
def role_of(beta, alpha, head_on_sector, abaft_beam):
    """The role code of A from β (bearing of B from A's bow) and α (of A from B's bow), deg: overtaking, being
    overtaken, head-on, give-way, crossing stand-on, tested in this order."""
    ab, aa = abs(beta), abs(alpha)
    if aa > abaft_beam:
        return OVERTAKING
    if ab > abaft_beam:
        return OVERTAKEN
    if ab <= head_on_sector and aa <= head_on_sector:
        return HEAD_ON
    if beta >= 0 and beta <= abaft_beam:
        return GIVE_WAY
    return CROSSING


@kernel
def _roles(beta, alpha, head_on_sector, abaft_beam, out):
    for k in range(beta.size):
        out[k] = role_of(beta[k], alpha[k], head_on_sector, abaft_beam)


def at_risk(g: Mapping[str, np.ndarray], cfg: JudgeConfig) -> np.ndarray:
    """Risk of collision (Rule 7) of each pair of a :func:`pair_geometry`: within ``encounter_range``, closing
    within ``risk_tcpa`` and passing nearer than ``risk_dcpa``."""
    tcpa = g["tcpa"]
    return (g["r"] <= cfg.encounter_range) & (tcpa > 0) & (tcpa <= cfg.risk_tcpa) & (g["dcpa"] < cfg.risk_dcpa)


@kernel
def is_at_risk(r, tcpa, dcpa, encounter_range, risk_tcpa, risk_dcpa):
    """:func:`at_risk` of one pair."""
    return r <= encounter_range and tcpa > 0 and tcpa <= risk_tcpa and dcpa < risk_dcpa


def pair_geometry(state: np.ndarray, J: int, quantities=None) -> dict[str, np.ndarray]:
    """The ``(E, J, N)`` pair quantities (``quantities``: :func:`pair_quantities` by default, or
    :func:`closing_quantities`) of one ``(E, N, 4)`` step, the first J ships as own ships."""
    x, y, heading, speed = (state[..., i] for i in range(4))
    quantities = pair_quantities if quantities is None else quantities
    return quantities(x[:, None, :] - x[:, :J, None], y[:, None, :] - y[:, :J, None], heading[:, :J, None],
                      speed[:, :J, None], heading[:, None, :], speed[:, None, :])  # fmt: skip


def pair_quantities(dx, dy, own_heading, own_speed, other_heading, other_speed) -> dict[str, np.ndarray]:
    """SPEC §10's quantities of (own A, other B) pairs, every argument broadcasting: ``dx, dy`` = p_B − p_A (m),
    headings (deg, nautical), speeds (m/s). Returns r, TCPA, DCPA (:func:`closing_quantities`), β (bearing of B
    from A's bow), α (of A from B's bow), the cross product e of B's heading with A's offset from B, and whether
    A is ahead of B: :func:`pair_step` over broadcast arrays."""
    arrays = floats(dx, dy, own_heading, own_speed, other_heading, other_speed)
    out = np.empty((6, arrays[0].size))
    ahead = np.empty(arrays[0].size, bool)
    bearing = np.degrees(np.arctan2(arrays[0], arrays[1]))
    _pair_steps(*(a.reshape(-1) for a in arrays), bearing.reshape(-1), out, ahead)
    shape = arrays[0].shape
    g = {k: out[i].reshape(shape) for i, k in enumerate(("r", "tcpa", "dcpa", "beta", "alpha", "cross"))}
    g["ahead"] = ahead.reshape(shape)
    return g


def closing_quantities(dx, dy, own_heading, own_speed, other_heading, other_speed) -> dict[str, np.ndarray]:
    """The distance r, TCPA and DCPA of pairs (SPEC §10; arguments as :func:`pair_quantities`): all that
    :func:`at_risk` needs; :func:`closing` over broadcast arrays."""
    arrays = floats(dx, dy, own_heading, own_speed, other_heading, other_speed)
    out = np.empty((3, arrays[0].size))
    _closings(*(a.reshape(-1) for a in arrays), out)
    return {k: out[i].reshape(arrays[0].shape) for i, k in enumerate(("r", "tcpa", "dcpa"))}


@kernel
def closing(dx, dy, own_heading, own_speed, other_heading, other_speed):
    """``(r, tcpa, dcpa)`` of one pair: ``w = v_B − v_A``, TCPA = −(d·w)/(w·w) (0 when w·w <= 1e-9), DCPA =
    |d + TCPA·w| when TCPA > 0, else r."""
    own_rad, other_rad = own_heading * DEG, other_heading * DEG
    return closing_of(dx, dy, math.sin(own_rad), math.cos(own_rad), own_speed, math.sin(other_rad),
                      math.cos(other_rad), other_speed)  # fmt: skip


@kernel
def closing_of(dx, dy, own_sin, own_cos, own_speed, other_sin, other_cos, other_speed):
    """:func:`closing` from the sines and cosines of the two headings (computed once per ship)."""
    wx = other_speed * other_sin - own_speed * own_sin
    wy = other_speed * other_cos - own_speed * own_cos
    w2 = wx * wx + wy * wy
    tcpa = -(dx * wx + dy * wy) / w2 if w2 > 1e-9 else 0.0
    r = math.hypot(dx, dy)
    dcpa = math.hypot(dx + tcpa * wx, dy + tcpa * wy) if tcpa > 0 else r
    return r, tcpa, dcpa


@kernel
def pair_step(dx, dy, own_heading, own_speed, other_heading, other_speed, bearing):
    """Every quantity of :func:`pair_quantities` of one pair, ``bearing`` the direction of ``(dx, dy)``
    (``np.degrees(np.arctan2(dx, dy))``, numpy's arctangent, which the caller computes over all pairs at
    once): ``(r, tcpa, dcpa, beta, alpha, cross, ahead)``."""
    own_rad, other_rad = own_heading * DEG, other_heading * DEG
    return pair_step_of(dx, dy, own_heading, math.sin(own_rad), math.cos(own_rad), own_speed, other_heading,
                        math.sin(other_rad), math.cos(other_rad), other_speed, bearing)  # fmt: skip


@kernel
def pair_step_of(dx, dy, own_heading, own_sin, own_cos, own_speed, other_heading, other_sin, other_cos, other_speed,
                 bearing):  # fmt: skip
    """:func:`pair_step` from the sines and cosines of the two headings (computed once per ship)."""
    r, tcpa, dcpa = closing_of(dx, dy, own_sin, own_cos, own_speed, other_sin, other_cos, other_speed)
    qx, qy = -dx, -dy  # A minus B; B's heading unit vector is (other_sin, other_cos)
    beta = wrap180_scalar(bearing - own_heading)
    alpha = wrap180_scalar(bearing + 180.0 - other_heading)
    return r, tcpa, dcpa, beta, alpha, other_sin * qy - other_cos * qx, qx * other_sin + qy * other_cos > 0


@kernel
def _pair_steps(dx, dy, own_heading, own_speed, other_heading, other_speed, bearing, out, ahead):
    for k in range(dx.size):
        (out[0, k], out[1, k], out[2, k], out[3, k], out[4, k], out[5, k], ahead[k]) = pair_step(
            dx[k], dy[k], own_heading[k], own_speed[k], other_heading[k], other_speed[k], bearing[k]
        )


def floats(*arrays) -> list[np.ndarray]:
    """The arguments as float64 arrays broadcast together (:func:`marine_pz.core.jit.broadcast`): the inputs of
    the array forms' loops."""
    return broadcast(*(np.asarray(a, dtype=np.float64) for a in arrays))


@kernel
def _closings(dx, dy, own_heading, own_speed, other_heading, other_speed, out):
    for k in range(dx.size):
        out[0, k], out[1, k], out[2, k] = closing(dx[k], dy[k], own_heading[k], own_speed[k], other_heading[k],
                                                  other_speed[k])  # fmt: skip
