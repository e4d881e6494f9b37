"""The verdicts (SPEC §10's table): which violations apply to each role, the steps at which each one-step
violation first occurred, and the charge of a violation at the step it becomes certain.

They read the encounter state of :mod:`marine_pz.rules.encounters` (role, k0, ψ_ref, s_ref, the CPA so far,
the release, the pending duty onsets) and keep only their own marks: per pair, the first step of a crossing
ahead, of a turn to port, of a starboard turn, of a course change and of a speed change, and the violations
charged so far. Violation i is bit ``1 << i`` of every bit mask (:data:`VIOLATION_NAMES` order).
"""

from __future__ import annotations

import numpy as np

from marine_pz.core.jit import kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar
from marine_pz.rules.encounters import (
    COLLISION_D,
    COURSE_TOL,
    DELAY,
    MAX_PORT,
    MIN_STBD,
    NEVER,
    RISK_STEPS,
    SAFE_D,
    SPEED_TOL,
)
from marine_pz.rules.geometry import STANDS_ON

__all__ = ["MARK_FIELDS", "VIOLATION_NAMES", "judge_step", "violation_count", "violation_names"]

VIOLATION_NAMES = ("collision", "too_close", "crossed_ahead", "starboard_to_starboard", "no_starboard_turn",
                   "turned_to_port", "course_changed", "speed_changed")  # fmt: skip
"""The violations, in SPEC §10's order; violation i is bit ``1 << i`` of the bit masks."""
COLLISION, TOO_CLOSE, CROSSED_AHEAD, STARBOARD_TO_STARBOARD, NO_STARBOARD_TURN, TURNED_TO_PORT, COURSE_CHANGED, \
    SPEED_CHANGED = (1 << i for i in range(len(VIOLATION_NAMES)))  # fmt: skip

APPLIES = np.array(
    [
        0,
        COLLISION | TOO_CLOSE | CROSSED_AHEAD,  # overtaking
        COLLISION | COURSE_CHANGED | SPEED_CHANGED,  # stand-on, being overtaken
        COLLISION | TOO_CLOSE | STARBOARD_TO_STARBOARD | NO_STARBOARD_TURN | TURNED_TO_PORT,  # head-on
        COLLISION | TOO_CLOSE | CROSSED_AHEAD,  # give-way
        COLLISION | TURNED_TO_PORT | COURSE_CHANGED | SPEED_CHANGED,  # stand-on, crossing
    ],
    dtype=np.int16,
)
"""The violations that apply to each role code (bit masks)."""
MARK_FIELDS = {"first_cross": np.int64, "first_port": np.int64, "first_stbd": np.int64, "first_course": np.int64,
               "first_speed": np.int64, "charged": np.int16}  # fmt: skip
"""The verdicts' own per-pair state and its dtype: the first step of each one-step violation, the bits charged."""
_POPCOUNT = np.array([bin(i).count("1") for i in range(1 << len(VIOLATION_NAMES))], dtype=np.int32)


def violation_names(bits: int) -> tuple[str, ...]:
    """The names of the violations in a bit mask, in :data:`VIOLATION_NAMES` order."""
    return tuple(name for i, name in enumerate(VIOLATION_NAMES) if int(bits) >> i & 1)


def violation_count(bits: np.ndarray) -> np.ndarray:
    """The number of violations in each bit mask of an integer array."""
    return _POPCOUNT[bits]


@kernel
def judge_step(t, R, p, ring_cross, ring_ahead, own_heading, own_speed, new, live, pending, active, closing, role, k0,
               psi_ref, speed0, min_r, k_cpa, beta_cpa, k_rel, first_cross, first_port, first_stbd, first_course,
               first_speed, charged_so_far, charged, done):  # fmt: skip
    """The verdicts of step ``t``, after the encounters' step (``new``, ``live`` and ``pending`` as
    :meth:`marine_pz.rules.encounters.Encounters.step` returns them): a new encounter's marks start afresh and
    take its steps since the onset, every live window's take this step; writes the violations that became
    certain (``charged``, bit masks) and the encounters whose judgement is done (``done``: closed and no charge
    left waiting)."""
    E, J, N = active.shape
    L = int(p[RISK_STEPS])
    for e in range(E):
        for j in range(J):
            for n in range(N):
                if new[e, j, n]:
                    first_cross[e, j, n] = first_port[e, j, n] = first_stbd[e, j, n] = NEVER
                    first_course[e, j, n] = first_speed[e, j, n] = NEVER
                    charged_so_far[e, j, n] = 0
                    for s in range(k0[e, j, n], t):
                        mark_step(e, j, n, s, R, p, ring_cross, ring_ahead, own_heading, own_speed, k0, psi_ref,
                                  speed0, first_cross, first_port, first_stbd, first_course, first_speed)  # fmt: skip
                if live[e, j, n]:
                    mark_step(e, j, n, t, R, p, ring_cross, ring_ahead, own_heading, own_speed, k0, psi_ref, speed0,
                              first_cross, first_port, first_stbd, first_course, first_speed)  # fmt: skip
                if not active[e, j, n]:  # no encounter: nothing charged, nothing to close
                    charged[e, j, n], done[e, j, n] = 0, False
                    continue
                bits = violations(e, j, n, t, L, pending[e, j], p, active, closing, role, min_r, k_cpa, beta_cpa,
                                  first_cross, first_port, first_stbd, first_course, first_speed, k_rel)  # fmt: skip
                charged[e, j, n] = bits & ~charged_so_far[e, j, n]
                charged_so_far[e, j, n] |= bits
                waiting = False
                if STANDS_ON[role[e, j, n]]:
                    for step in (first_course[e, j, n], first_speed[e, j, n]):
                        waiting |= (step <= k_cpa[e, j, n] and step < k_rel[e, j, n]
                                    and not release_known(step, t, L, pending[e, j]))  # fmt: skip
                done[e, j, n] = closing[e, j, n] and not waiting


@kernel
def mark_step(e, j, n, s, R, p, ring_cross, ring_ahead, own_heading, own_speed, k0, psi_ref, speed0, first_cross,
              first_port, first_stbd, first_course, first_speed):  # fmt: skip
    """Fold step ``s`` into the marks of pair (e, j, n): the first step of each one-step violation (a crossing
    of B's course line ahead of B, a turn to port past ``max_port_turn``, a starboard turn of
    ``min_starboard_turn``, a course change past ``course_tolerance`` from k_s = k0 + ``check_delay`` on, a speed
    change past ``speed_tolerance``), turns measured from ψ_ref."""
    c, b = s % R, (s - 1) % R
    turn = wrap180_scalar(own_heading[c, e, j] - psi_ref[e, j, n])
    e0, e1 = ring_cross[b, e, j, n], ring_cross[c, e, j, n]
    crossing = e0 * e1 < 0 or (e0 != 0 and e1 == 0)
    if s > k0[e, j, n] and crossing and ring_ahead[c, e, j, n] and first_cross[e, j, n] == NEVER:
        first_cross[e, j, n] = s
    checked = s >= k0[e, j, n] + p[DELAY]
    if checked and turn < -p[MAX_PORT] and first_port[e, j, n] == NEVER:
        first_port[e, j, n] = s
    if turn >= p[MIN_STBD] and first_stbd[e, j, n] == NEVER:
        first_stbd[e, j, n] = s
    if checked and abs(turn) > p[COURSE_TOL] and first_course[e, j, n] == NEVER:
        first_course[e, j, n] = s
    if abs(own_speed[c, e, j] - speed0[e, j, n]) > p[SPEED_TOL] and first_speed[e, j, n] == NEVER:
        first_speed[e, j, n] = s


@kernel
def release_known(step, t, L, pending):
    """Whether no duty window can still be found to cover ``step``."""
    return t >= step + L - 1 or pending > step


@kernel
def violations(e, j, n, t, L, pending, p, active, closing, role, min_r, k_cpa, beta_cpa, first_cross, first_port,
               first_stbd, first_course, first_speed, k_rel):  # fmt: skip
    """The bit mask of the violations of pair (e, j, n) certain at step ``t`` (SPEC §10's table), 0 when it has
    no encounter running."""
    if not active[e, j, n]:
        return 0
    cpa = k_cpa[e, j, n]
    bits = 0
    if min_r[e, j, n] <= p[COLLISION_D]:
        bits |= COLLISION
    if min_r[e, j, n] < p[SAFE_D]:
        bits |= TOO_CLOSE
    if first_cross[e, j, n] <= cpa:
        bits |= CROSSED_AHEAD
    if first_port[e, j, n] <= cpa:
        bits |= TURNED_TO_PORT
    step = first_course[e, j, n]
    if step <= cpa and step < k_rel[e, j, n] and release_known(step, t, L, pending):
        bits |= COURSE_CHANGED
    step = first_speed[e, j, n]
    if step <= cpa and step < k_rel[e, j, n] and release_known(step, t, L, pending):
        bits |= SPEED_CHANGED
    if closing[e, j, n] and beta_cpa[e, j, n] > 0:
        bits |= STARBOARD_TO_STARBOARD
    if closing[e, j, n] and first_stbd[e, j, n] > cpa:
        bits |= NO_STARBOARD_TURN
    return bits & APPLIES[role[e, j, n]]
