"""The duties of SPEC §11, read online from the one encounter state (:mod:`marine_pz.rules.encounters`): per
ordered pair (A, B) at the current step, what A owes B for its next actions.

- A duty starts at the first step of a run of risk (anticipation: the judge will date the onset k0 to that step
  once the run reaches ``risk_steps``), with the role, ψ_ref and s_ref = s_A,k0 that the encounter will take
  there (the ring holds that step and the one before it); it is dropped when the run breaks before
  ``risk_steps`` steps, and from then on it is the judge's encounter, whose open window (not closing) gives
  role, k0, ψ_ref and s_ref exactly. A pair whose window is open has no anticipated duty.
- ``hold`` (stand-on: being overtaken, or crossing): course and speed kept, from k_s = k0 + ``check_delay`` for
  the course, until the release or the CPA. The release is §10's k_rel: the give-way ship plainly not keeping
  out of the way (TCPA ≤ ``release_tcpa`` and DCPA < ``release_dcpa`` at a step since the onset), or a duty of
  A to keep out of the way of a third ship — a confirmed one (a duty window of the judge) or, with
  ``release="anticipated"``, also a run of risk with a third ship whose first step gives A that duty.
- ``no_port`` (head-on, or crossing stand-on): no turn to port past ψ_ref − 10°, from the onset to the CPA,
  also after the release.
- ``give_way`` (give-way, overtaking, head-on): the learner's duty to keep out of the way, reported (and masked
  only where the world's shield is asked to, by its own test).

The CPA ends a hold and a no-port duty by one of two rules (``hold_end``): ``"opening"``, at a step where
TCPA ≤ 0 and the range is opening (the step after the closest point of approach so far), or ``"window"``, only
when the judge's window closes (the range leaves the encounter range, a ship leaves).
"""

from __future__ import annotations

import numpy as np

from marine_pz.core.jit import kernel
from marine_pz.rules.encounters import RELEASE_DCPA, RELEASE_TCPA, RISK_STEPS, course_at_onset
from marine_pz.rules.geometry import CROSSING, GIVE_WAY, HEAD_ON, KEEPS_CLEAR, OVERTAKEN, OVERTAKING
from marine_pz.rules.tracker import JudgeTracker

__all__ = [
    "DUTY_NAMES",
    "GIVE_WAY_DUTY",
    "HOLD",
    "HOLD_ENDS",
    "NO_PORT",
    "RELEASES",
    "current_duties",
    "duty_names",
    "step_duties",
]

HOLD, NO_PORT, GIVE_WAY_DUTY = 1, 2, 4
"""The duty bits of a pair (a crossing stand-on ship holds and turns no further to port: both bits)."""
DUTY_NAMES = ("hold", "no_port", "give_way")
"""The duty of each bit, in bit order."""
RELEASES = ("confirmed", "anticipated")
"""Which third-ship duties release a hold: the judge's confirmed duty windows only, or also anticipated ones."""
HOLD_ENDS = ("opening", "window")
"""The rule that ends a hold and a no-port duty at the CPA (the module docstring)."""


def duty_names(bits: int) -> tuple[str, ...]:
    """The names of the duties in a bit mask, in :data:`DUTY_NAMES` order."""
    return tuple(name for i, name in enumerate(DUTY_NAMES) if int(bits) >> i & 1)


def current_duties(
    tracker: JudgeTracker, release: str = "confirmed", hold_end: str = "window"
) -> dict[str, np.ndarray]:
    """The duties of every (own, other) pair of a judge's tracker at its last step (:func:`step_duties`).

    Args:
        tracker: the judge's tracker, after its :meth:`~marine_pz.rules.tracker.JudgeTracker.update` (or restart)
            of the step.
        release: ``"confirmed"`` or ``"anticipated"`` (:data:`RELEASES`).
        hold_end: ``"opening"`` or ``"window"`` (:data:`HOLD_ENDS`).

    Returns:
        ``(E, J, N)`` arrays: ``kind`` (int8 duty bits), ``k0`` (the onset), ``psi_ref`` (deg), ``speed_ref``
        (m/s) and ``confirmed`` (bool).
    """
    if release not in RELEASES or hold_end not in HOLD_ENDS:
        raise ValueError(f"release must be one of {RELEASES} and hold_end one of {HOLD_ENDS}, got {release!r}, "
                         f"{hold_end!r}")  # fmt: skip
    enc, shape = tracker.encounters, tracker.shape
    out = {"kind": np.zeros(shape, np.int8), "k0": np.zeros(shape, np.int64), "psi_ref": np.zeros(shape),
           "speed_ref": np.zeros(shape), "confirmed": np.zeros(shape, bool)}  # fmt: skip
    if tracker.t < 0:
        return out
    ring, own = enc.pair, enc.own
    step_duties(tracker.t, enc.ring, enc.p, release == "anticipated", hold_end == "window", ring["r"], ring["tcpa"],
                ring["dcpa"], ring["role"], ring["contig"], own["heading"], own["speed"], own["own_ok"], enc.duty,
                enc.run, enc.active, enc.closing, enc.role, enc.k0, enc.psi_ref, enc.speed0, enc.k_rel, out["kind"],
                out["k0"], out["psi_ref"], out["speed_ref"], out["confirmed"])  # fmt: skip
    return out


@kernel
def step_duties(t, R, p, anticipated_release, window_end, ring_r, ring_tcpa, ring_dcpa, ring_role, ring_contig,
                own_heading, own_speed, own_ok, duty, run, active, closing, role, k0, psi_ref, speed0, k_rel, kind,
                duty_k0, duty_psi, duty_speed, confirmed):  # fmt: skip
    """The duties of every pair at step ``t``, after the encounters' step of the tracker: writes ``kind`` (the
    duty bits), ``duty_k0`` (the onset, confirmed or anticipated), ``duty_psi`` (ψ_ref), ``duty_speed`` (s_ref)
    and ``confirmed`` (from an open window), all ``(E, J, N)``."""
    E, J, N = run.shape
    L = int(p[RISK_STEPS])
    slot, before = t % R, (t - 1) % R
    for e in range(E):
        for j in range(J):
            # A duty of the own ship to keep out of the way of some ship at this step: confirmed (the judge's duty
            # window) or anticipated (a run of risk whose first step gives that role).
            duty_now = duty[slot, e, j]
            duty_soon = duty_now
            if anticipated_release:
                for n in range(N):
                    steps = run[e, j, n]
                    if not active[e, j, n] and 1 <= steps < L and KEEPS_CLEAR[ring_role[(t - steps + 1) % R, e, j, n]]:
                        duty_soon = True
            for n in range(N):
                kind[e, j, n], confirmed[e, j, n] = 0, False
                steps = run[e, j, n]
                if active[e, j, n] and not closing[e, j, n]:
                    code, start = role[e, j, n], k0[e, j, n]
                    psi, speed = psi_ref[e, j, n], speed0[e, j, n]
                    released = k_rel[e, j, n] <= t or (anticipated_release and duty_soon)
                    confirmed[e, j, n] = True
                elif not active[e, j, n] and 1 <= steps < L:
                    start = t - steps + 1
                    s0 = start % R
                    code = ring_role[s0, e, j, n]
                    psi = course_at_onset(e, j, start, R, p, own_heading, own_ok)
                    speed = own_speed[s0, e, j]
                    released = anticipated_release and duty_soon
                    for s in range(start, t + 1):
                        c = s % R
                        released |= duty[c, e, j] or (ring_tcpa[c, e, j, n] <= p[RELEASE_TCPA]
                                                      and ring_dcpa[c, e, j, n] < p[RELEASE_DCPA])  # fmt: skip
                else:
                    continue
                past_cpa = (not window_end and ring_tcpa[slot, e, j, n] <= 0.0 and ring_contig[slot, e, j, n]
                            and ring_r[slot, e, j, n] > ring_r[before, e, j, n])  # fmt: skip
                bits = 0
                if code == OVERTAKING or code == GIVE_WAY or code == HEAD_ON:
                    bits |= GIVE_WAY_DUTY
                if not past_cpa:
                    if (code == OVERTAKEN or code == CROSSING) and not released:
                        bits |= HOLD
                    if code == HEAD_ON or code == CROSSING:
                        bits |= NO_PORT
                kind[e, j, n] = bits
                duty_k0[e, j, n], duty_psi[e, j, n], duty_speed[e, j, n] = start, psi, speed
