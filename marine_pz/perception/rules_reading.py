"""The rules reading of the grid's classes (``ColregConfig.colreg_reading="rules"``): the judge's roles
(SPEC §10, :mod:`marine_pz.rules.geometry`) drawn as the grid's COLREG classes (SPEC §6 codes,
:mod:`marine_pz.perception.colregs`) while a pair is at risk of collision. Perception reads the Rules here;
the Rules never read perception.
"""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.core.jit import DEG, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar
from marine_pz.perception import colregs
from marine_pz.rules.geometry import floats, is_at_risk, role_of

__all__ = ["judge_constants", "rules_class", "rules_classes"]

_CLASS_OF_ROLE = np.array([colregs.NONE, colregs.OVERTAKING, colregs.STAND_ON, colregs.HEAD_ON, colregs.GIVE_WAY,
                           colregs.STAND_ON], dtype=np.int8)  # fmt: skip
"""The grid class (``marine_pz.perception.colregs`` codes) of each role code, for the rules reading of the grid."""


def judge_constants(cfg: JudgeConfig) -> np.ndarray:
    """The float64 numbers of :func:`rules_class`: encounter range, risk TCPA and DCPA, the head-on sector and
    the abaft-the-beam angle."""
    return np.array([cfg.encounter_range, cfg.risk_tcpa, cfg.risk_dcpa, cfg.head_on_sector, cfg.abaft_beam])


def rules_classes(dx, dy, own_heading, own_speed, other_heading, other_speed, cfg: JudgeConfig) -> np.ndarray:
    """The rules reading of the grid's classes (``ColregConfig.colreg_reading="rules"``): each pair's role by
    this judge's definitions at this step, where the pair is at risk of collision at this step, as a
    ``marine_pz.perception.colregs`` class code (overtaking, stand-on for being overtaken or crossing, head-on,
    give-way; ``NONE`` where not at risk). Arguments as :func:`pair_quantities`; :func:`rules_class` over
    broadcast arrays."""
    arrays = floats(dx, dy, own_heading, own_speed, other_heading, other_speed)
    out = np.empty(arrays[0].shape, np.int8)
    _rules_classes(*(a.reshape(-1) for a in arrays), judge_constants(cfg), out.reshape(-1))
    return out


@kernel
def rules_class(dx, dy, cos_h, sin_h, own_heading, own_speed, other_heading, other_speed, encounter_range, risk_tcpa,
                risk_dcpa, head_on_sector, abaft_beam):  # fmt: skip
    """:func:`rules_classes` of one pair, ``cos_h, sin_h`` the cosine and sine of the own heading, the numbers
    those of :func:`judge_constants`."""
    other_rad = other_heading * DEG
    wx = other_speed * math.sin(other_rad) - own_speed * sin_h
    wy = other_speed * math.cos(other_rad) - own_speed * cos_h
    w2 = wx * wx + wy * wy
    tcpa = -(dx * wx + dy * wy) / w2 if w2 > 1e-9 else 0.0
    r = math.hypot(dx, dy)
    dcpa = math.hypot(dx + tcpa * wx, dy + tcpa * wy) if tcpa > 0 else r
    if not is_at_risk(r, tcpa, dcpa, encounter_range, risk_tcpa, risk_dcpa):
        return colregs.NONE
    # The bearing with the compiled arctangent (numpy's may differ in the last bit).
    bearing_to_b = math.atan2(dx, dy) * (180.0 / math.pi)
    beta = wrap180_scalar(bearing_to_b - own_heading)
    alpha = wrap180_scalar(bearing_to_b + 180.0 - other_heading)
    return _CLASS_OF_ROLE[role_of(beta, alpha, head_on_sector, abaft_beam)]


@kernel
def _rules_classes(dx, dy, own_heading, own_speed, other_heading, other_speed, p, out):
    for k in range(dx.size):
        own_rad = own_heading[k] * DEG
        out[k] = rules_class(dx[k], dy[k], math.cos(own_rad), math.sin(own_rad), own_heading[k], own_speed[k],
                             other_heading[k], other_speed[k], p[0], p[1], p[2], p[3], p[4])  # fmt: skip
