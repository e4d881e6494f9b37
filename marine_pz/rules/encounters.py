"""The per-pair encounter state (SPEC §10), kept online step by step: one implementation that the judge's
verdicts (:mod:`marine_pz.rules.verdicts`) read, over recorded tracks and in a running world alike.

For E worlds with J own ships among N ships (the own ships first), :class:`Encounters` holds

- **the ring**: the pair geometry (r, β, α, TCPA, DCPA, the cross product e and "ahead" of the course-line
  test, the role A would have, whether both tracks are unbroken) and each own ship's heading and speed, for
  the last ``risk_steps + 1`` steps (an onset's ``risk_steps`` steps and the step before it, whose heading
  gives the rate term of ψ_ref), each step in slot ``t % (risk_steps + 1)``;
- **the runs of risk**: per pair, the number of consecutive steps of risk (Rule 7) up to the last step, and
  each ship's track breaks (an absence, a jump farther than half the arena, a new start);
- **the encounters**: per pair, whether one is running (``active``) and its window has closed (``closing``,
  the verdict may still wait), the role fixed at onset, k0, the window's end k1, ψ_ref and s_ref = s_A,k0,
  the CPA so far (r, step, β), the release k_rel, and the geometry at onset;
- **the duty windows**: per own ship, which of the ring's steps lie in the window of an encounter in which it
  keeps out of the way (give-way, head-on, overtaking), which releases its stand-on encounters.

An encounter opens ``risk_steps - 1`` steps after its onset, when the run reaches ``risk_steps``: it is dated
back to the run's first step, whose role, ψ_ref and s_ref it takes, and the steps since are replayed. Its window
closes at the step before the first at which the pair is no longer present, unbroken and within range, or at
the step a ship leaves.

Every array is ``(E, J, N)`` unless named otherwise; steps are global indices of the tracker's steps.
"""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.core.jit import DEG, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar
from marine_pz.rules.geometry import KEEPS_CLEAR, STANDS_ON, is_at_risk, pair_step_of, role_of

__all__ = ["ENCOUNTER_FIELDS", "NEVER", "OWN_FIELDS", "PAIR_FIELDS", "Encounters", "constants"]

NEVER = np.iinfo(np.int64).max // 4
"""A step that never comes (an unset first step, or no release)."""
PAIR_FIELDS = ("r", "beta", "alpha", "tcpa", "dcpa", "cross", "ahead", "role", "contig")
"""Per-pair quantities of each step kept in the ring (the last ``risk_steps + 1`` steps)."""
OWN_FIELDS = ("heading", "speed", "own_ok")
"""Per-own-ship quantities of each step kept in the ring; ``own_ok``: present with an unbroken track."""
ENCOUNTER_FIELDS = {
    "active": bool, "closing": bool, "role": np.int8, "k0": np.int64, "k_end": np.int64, "psi_ref": np.float64,
    "speed0": np.float64, "min_r": np.float64, "k_cpa": np.int64, "beta_cpa": np.float64, "k_rel": np.int64,
    "r0": np.float64, "beta0": np.float64, "alpha0": np.float64, "tcpa0": np.float64, "dcpa0": np.float64,
}  # fmt: skip
"""The running encounter of each pair and its dtype (the module docstring says what each holds)."""
_TRACK_FIELDS = ("duty", "run", "prev_xy", "prev_present", "broke")

_CONSTANTS = ("encounter_range", "risk_tcpa", "risk_dcpa", "risk_steps", "head_on_sector", "abaft_beam",
              "collision_distance", "safe_distance", "course_lead", "check_delay", "min_starboard_turn",
              "max_port_turn", "course_tolerance", "speed_tolerance", "release_tcpa", "release_dcpa")  # fmt: skip
(RANGE, RISK_TCPA, RISK_DCPA, RISK_STEPS, SECTOR, ABAFT, COLLISION_D, SAFE_D, LEAD, DELAY, MIN_STBD, MAX_PORT,
 COURSE_TOL, SPEED_TOL, RELEASE_TCPA, RELEASE_DCPA) = range(len(_CONSTANTS))  # fmt: skip
"""The index of each judge number in :func:`constants` (the kernels' ``p``)."""


def constants(cfg: JudgeConfig) -> np.ndarray:
    """The numbers of a :class:`JudgeConfig` as float64, in the kernels' order (their ``p``)."""
    return np.array([float(getattr(cfg, name)) for name in _CONSTANTS])


def _ring_kind(name: str) -> type:
    return {"ahead": bool, "contig": bool, "role": np.int8}.get(name, np.float64)


class Encounters:
    """The encounter state of E worlds with J own ships among N ships (the own ships first).

    Args:
        n_envs, n_own, n_ships: E, J and N.
        config: the judge's numbers.
        jump: a ship whose position moves farther than this in one step breaks its track (m); half the arena.
    """

    def __init__(self, n_envs: int, n_own: int, n_ships: int, config: JudgeConfig, jump: float = np.inf) -> None:
        E, J, N = self.shape = (int(n_envs), int(n_own), int(n_ships))
        self.config, self.jump, self.p = config, float(jump), constants(config)
        self.ring = R = config.risk_steps + 1  # steps kept: an onset's risk_steps and the step before it
        self.pair = {k: np.zeros((R, E, J, N), _ring_kind(k)) for k in PAIR_FIELDS}
        self.own = {k: np.zeros((R, E, J), bool if k == "own_ok" else np.float64) for k in OWN_FIELDS}
        self.duty = np.zeros((R, E, J), dtype=bool)  # steps covered by a duty window of each own ship
        self.run = np.zeros((E, J, N), dtype=np.int64)  # consecutive steps of risk up to the last step
        self.prev_xy = np.zeros((E, N, 2))
        self.prev_present = np.zeros((E, N), dtype=bool)
        self.broke = np.ones((E, N), dtype=bool)  # each ship's track does not reach back to the step before
        for name, kind in ENCOUNTER_FIELDS.items():
            setattr(self, name, np.zeros((E, J, N), kind))

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of every array (the ring's as ``pair_<name>`` and ``own_<name>``)."""
        out = {name: getattr(self, name).copy() for name in (*ENCOUNTER_FIELDS, *_TRACK_FIELDS)}
        out.update({f"pair_{k}": v.copy() for k, v in self.pair.items()})
        out.update({f"own_{k}": v.copy() for k, v in self.own.items()})
        return out

    def load(self, name: str, value: np.ndarray) -> None:
        """Set one array of :meth:`state_dict` (already checked for shape and cast)."""
        if name.startswith("pair_"):
            self.pair[name[5:]] = value
        elif name.startswith("own_"):
            self.own[name[4:]] = value
        else:
            setattr(self, name, value)

    # ------------------------------------------------------------------ stepping
    def write(self, t: int, state: np.ndarray, present: np.ndarray, fresh: np.ndarray | None, advance: bool) -> None:
        """Step ``t``'s geometry into the ring, the tracks' breaks and the runs of risk (:func:`write_step`).

        Args:
            state: ``(E, N, 4)`` x, y (m), heading (deg), speed (m/s).
            present: ``(E, N)`` bool.
            fresh: ``(E, N)`` bool, tracks that start anew at this step; None: none.
            advance: False for a restart of the current step, whose runs start anew only for the fresh ships.
        """
        E, J, N = self.shape
        state = np.asarray(state, dtype=np.float64)
        present = np.asarray(present, dtype=bool)
        if state.shape != (E, N, 4) or present.shape != (E, N):
            raise ValueError(f"state must be {(E, N, 4)} and present {(E, N)}, got {state.shape}, {present.shape}")
        state = np.ascontiguousarray(state)
        x, y = state[..., 0], state[..., 1]
        # numpy's arctangent for the bearings, over all pairs at once (the compiled one may differ in the last bit)
        bearing = np.degrees(np.arctan2(x[:, None, :] - x[:, :J, None], y[:, None, :] - y[:, :J, None]))
        ring, own = self.pair, self.own
        write_step(t, self.ring, advance, state, present, np.zeros((E, N), bool) if fresh is None else
                   np.asarray(fresh, dtype=bool), fresh is not None, bearing, self.jump, self.p, self.prev_xy,
                   self.prev_present, self.broke, self.run, ring["r"], ring["beta"], ring["alpha"], ring["tcpa"],
                   ring["dcpa"], ring["cross"], ring["ahead"], ring["role"], ring["contig"], own["heading"],
                   own["speed"], own["own_ok"])  # fmt: skip

    def step(self, t: int, leaving: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The encounters' step ``t`` (:func:`step_encounters`), after :meth:`write`.

        Returns:
            ``new`` (the pairs whose encounter opened at this step, dated back to its onset), ``live`` (the
            pairs whose window takes this step) and ``pending`` (``(E, J)``: the earliest onset a duty encounter
            of each own ship may still turn out to have; :data:`NEVER` if none).
        """
        E, J, N = self.shape
        new, live, pending = np.empty(self.shape, bool), np.empty(self.shape, bool), np.empty((E, J), np.int64)
        leaving = np.zeros((E, N), bool) if leaving is None else np.asarray(leaving, dtype=bool)
        ring, own = self.pair, self.own
        step_encounters(t, self.ring, self.p, leaving, ring["r"], ring["beta"], ring["alpha"], ring["tcpa"],
                        ring["dcpa"], ring["role"], ring["contig"], own["heading"], own["speed"], own["own_ok"],
                        self.duty, self.run, self.active, self.closing, self.role, self.k0, self.k_end, self.psi_ref,
                        self.speed0, self.min_r, self.k_cpa, self.beta_cpa, self.k_rel, self.r0, self.beta0,
                        self.alpha0, self.tcpa0, self.dcpa0, new, live, pending)  # fmt: skip
        return new, live, pending

    def drop(self, fresh: np.ndarray) -> None:
        """Drop the encounters and duty windows of the ships in ``fresh`` ((E, N) bool): a new start."""
        J = self.shape[1]
        touched = fresh[:, :J, None] | fresh[:, None, :]
        self.active[touched] = False
        self.closing[touched] = False
        self.duty[:, fresh[:, :J]] = False

    def retire(self, done: np.ndarray) -> None:
        """The encounters ``done`` ((E, J, N) bool: closed, their verdict final) leave the running ones."""
        if done.any():
            self.active[done] = False
            self.closing[done] = False


@kernel
def write_step(t, R, advance, state, present, fresh, has_fresh, bearing, jump, p, prev_xy, prev_present, broke, run,
               ring_r, ring_beta, ring_alpha, ring_tcpa, ring_dcpa, ring_cross, ring_ahead, ring_role, ring_contig,
               own_heading, own_speed, own_ok):  # fmt: skip
    """Step ``t``'s geometry of every (own, other) pair into ring slot ``t % R``, the tracks' breaks and the runs
    of consecutive steps of risk. A track breaks where the ship was absent at the step before or jumped farther
    than ``jump``, and where ``fresh`` (a new start); ``advance`` False: a restart of the current step, whose
    runs start anew only for the fresh ships."""
    E, N = present.shape
    J = run.shape[1]
    slot = t % R
    sin_h, cos_h = np.empty(N), np.empty(N)
    for e in range(E):
        for n in range(N):
            if advance:
                step = math.hypot(state[e, n, 0] - prev_xy[e, n, 0], state[e, n, 1] - prev_xy[e, n, 1])
                broke[e, n] = not prev_present[e, n] or step > jump
            if has_fresh and fresh[e, n]:
                broke[e, n] = True
            rad = state[e, n, 2] * DEG
            sin_h[n], cos_h[n] = math.sin(rad), math.cos(rad)
        for j in range(J):
            own_heading[slot, e, j], own_speed[slot, e, j] = state[e, j, 2], state[e, j, 3]
            own_ok[slot, e, j] = present[e, j] and not broke[e, j]
            for n in range(N):
                r, tcpa, dcpa, beta, alpha, cross, ahead = pair_step_of(
                    state[e, n, 0] - state[e, j, 0], state[e, n, 1] - state[e, j, 1], state[e, j, 2], sin_h[j],
                    cos_h[j], state[e, j, 3], state[e, n, 2], sin_h[n], cos_h[n], state[e, n, 3],
                    bearing[e, j, n])  # fmt: skip
                valid = present[e, j] and present[e, n] and n != j
                contig = valid and not broke[e, j] and not broke[e, n]
                risk = valid and is_at_risk(r, tcpa, dcpa, p[RANGE], p[RISK_TCPA], p[RISK_DCPA])
                if advance:
                    steps = run[e, j, n] + 1 if contig else 1
                else:
                    steps = 1 if has_fresh and (fresh[e, j] or fresh[e, n]) else run[e, j, n]
                run[e, j, n] = steps if risk else 0
                ring_r[slot, e, j, n], ring_tcpa[slot, e, j, n], ring_dcpa[slot, e, j, n] = r, tcpa, dcpa
                ring_beta[slot, e, j, n], ring_alpha[slot, e, j, n] = beta, alpha
                ring_cross[slot, e, j, n], ring_ahead[slot, e, j, n] = cross, ahead
                ring_role[slot, e, j, n] = role_of(beta, alpha, p[SECTOR], p[ABAFT])
                ring_contig[slot, e, j, n] = contig
    for e in range(E):
        for n in range(N):
            prev_xy[e, n, 0], prev_xy[e, n, 1] = state[e, n, 0], state[e, n, 1]
            prev_present[e, n] = present[e, n]


@kernel
def course_at_onset(e, j, start, R, p, own_heading, own_ok):
    """ψ_ref of own ship (e, j) for an onset at step ``start`` (in the ring): where it steadies if it centres its
    helm, ψ_A,k0 + ``course_lead`` × wrap(ψ_A,k0 − ψ_A,k0−1), the rate term 0 where its track does not reach
    k0 − 1."""
    s0, before = start % R, (start - 1) % R
    heading = own_heading[s0, e, j]
    rate = wrap180_scalar(heading - own_heading[before, e, j]) if own_ok[s0, e, j] else 0.0
    return heading + p[LEAD] * rate


@kernel
def step_encounters(t, R, p, leaving, ring_r, ring_beta, ring_alpha, ring_tcpa, ring_dcpa, ring_role, ring_contig,
                    own_heading, own_speed, own_ok, duty, run, active, closing, role, k0, k_end, psi_ref, speed0,
                    min_r, k_cpa, beta_cpa, k_rel, r0, beta0, alpha0, tcpa0, dcpa0, new, live,
                    pending):  # fmt: skip
    """Step ``t`` of every encounter, in place: windows that no longer reach this step close at the step before;
    the pairs with ``risk_steps`` steps of risk open their encounter at its first (its steps since replayed);
    every open window takes this step; the duty windows of each own ship are noted; windows of ships
    ``leaving`` close here; stand-on ships are released by a duty. Writes ``new``, ``live`` and ``pending``
    (:meth:`Encounters.step`)."""
    E, J, N = run.shape
    L = int(p[RISK_STEPS])
    slot = t % R
    for e in range(E):
        for j in range(J):
            opened = False
            for n in range(N):
                if active[e, j, n] and not closing[e, j, n]:
                    if not (ring_contig[slot, e, j, n] and ring_r[slot, e, j, n] <= p[RANGE]):
                        closing[e, j, n] = True  # the window ended at the step before
                        k_end[e, j, n] = t - 1
                new[e, j, n] = not active[e, j, n] and run[e, j, n] >= L
                if new[e, j, n]:  # found risk_steps - 1 steps after its onset: open it there, replay the steps since
                    opened = True
                    start, s0 = t - L + 1, (t - L + 1) % R
                    active[e, j, n], closing[e, j, n] = True, False
                    role[e, j, n], k0[e, j, n] = ring_role[s0, e, j, n], start
                    psi_ref[e, j, n] = course_at_onset(e, j, start, R, p, own_heading, own_ok)
                    speed0[e, j, n] = own_speed[s0, e, j]
                    min_r[e, j, n], k_cpa[e, j, n], beta_cpa[e, j, n], k_rel[e, j, n] = np.inf, start, 0.0, NEVER
                    r0[e, j, n], beta0[e, j, n], alpha0[e, j, n] = (ring_r[s0, e, j, n], ring_beta[s0, e, j, n],
                                                                    ring_alpha[s0, e, j, n])  # fmt: skip
                    tcpa0[e, j, n], dcpa0[e, j, n] = ring_tcpa[s0, e, j, n], ring_dcpa[s0, e, j, n]
                    for s in range(start, t):
                        track_step(e, j, n, s, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, min_r, k_cpa, beta_cpa,
                                   k_rel)  # fmt: skip
                live[e, j, n] = active[e, j, n] and not closing[e, j, n]
                if live[e, j, n]:
                    track_step(e, j, n, t, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, min_r, k_cpa, beta_cpa,
                               k_rel)  # fmt: skip
            # The steps in a duty window of the own ship (a new window's back to its onset).
            in_duty, new_duty = False, False
            for n in range(N):
                if live[e, j, n] and KEEPS_CLEAR[role[e, j, n]]:
                    in_duty = True
                    new_duty |= new[e, j, n]
            duty[slot, e, j] = in_duty
            if opened and new_duty:
                for s in range(t - L + 1, t):
                    duty[s % R, e, j] = True
            for n in range(N):
                if live[e, j, n] and (leaving[e, j] or leaving[e, n]):
                    closing[e, j, n] = True
                    k_end[e, j, n] = t
            # A stand-on ship is released at the first step of its window in a duty window (those of the last
            # risk_steps steps may have changed at this step).
            for n in range(N):
                if active[e, j, n] and STANDS_ON[role[e, j, n]]:
                    last = k_end[e, j, n] if closing[e, j, n] else t
                    for s in range(max(t - L + 1, 0), t + 1):
                        if duty[s % R, e, j] and k0[e, j, n] <= s <= last:
                            k_rel[e, j, n] = min(k_rel[e, j, n], s)
            # The earliest step at which a duty encounter may still turn out to have started (a run of risk
            # shorter than risk_steps with a ship to keep clear of at the run's first step).
            first = NEVER
            for n in range(N):
                steps = run[e, j, n]
                if not active[e, j, n] and 1 <= steps < L and not (leaving[e, j] or leaving[e, n]):
                    start = t - steps + 1
                    if KEEPS_CLEAR[ring_role[start % R, e, j, n]]:
                        first = min(first, start)
            pending[e, j] = first


@kernel
def track_step(e, j, n, s, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, min_r, k_cpa, beta_cpa, k_rel):
    """Fold step ``s`` into the running encounter of pair (e, j, n): the CPA so far (the first step of the
    smallest distance) and the release by the give-way ship's failure (TCPA ≤ ``release_tcpa`` and DCPA <
    ``release_dcpa``)."""
    c = s % R
    r = ring_r[c, e, j, n]
    if r < min_r[e, j, n]:
        min_r[e, j, n], k_cpa[e, j, n], beta_cpa[e, j, n] = r, s, ring_beta[c, e, j, n]
    if ring_tcpa[c, e, j, n] <= p[RELEASE_TCPA] and ring_dcpa[c, e, j, n] < p[RELEASE_DCPA]:
        k_rel[e, j, n] = min(k_rel[e, j, n], s)
