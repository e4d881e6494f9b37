"""The COLREG judge (SPEC §10): from tracks alone, did each ship obey Rules 13-17 in each encounter that
involved a risk of collision (Rules 7-8)?

The judge never reads the grid's COLREG classes (SPEC §6, the paper's perception reading): it judges any
tracks — this simulator's, another simulator's, recorded AIS — and cannot be gamed by the encoding. Every
number below is a field of :class:`~marine_pz.core.config.JudgeConfig` (default in brackets).

**Input.** Per ship, per step k (Δt = 1 s): x, y (m), heading ψ (deg, nautical), speed s (m/s), or absent.
A jump of a ship's position by more than half the arena between two consecutive steps (a mover wrapping at
an edge) breaks its track there, as does an absence; no window spans a break. Judged ships ("own", A): the
agents or whichever ships the caller names; their targets (B): every other ship.

**Per ordered pair (A, B), per step where both are present:** d = p_B − p_A, r = |d|, v = s·(sin ψ, cos ψ),
w = v_B − v_A; TCPA = −(d·w)/(w·w) if w·w > 1e-9 else 0; DCPA = |d + TCPA·w| if TCPA > 0 else r;
β = bearing of B from A's bow and α = bearing of A from B's bow, both in (−180°, 180°], starboard positive.

**Risk of collision** at step k: r ≤ ``encounter_range`` [120 m] and 0 < TCPA ≤ ``risk_tcpa`` [60 s] and
DCPA < ``risk_dcpa`` [39 m].

**Encounter.** It starts at the first step k0 at which risk holds for ``risk_steps`` [3] consecutive steps
(both present throughout, no break). Its window runs from k0 to k1, the last step such that both ships are
present and within ``encounter_range`` at every step of [k0, k1] with no break. The CPA is the step k_cpa of
the window with the smallest r (the first, on a tie), r_cpa that distance. After the window closes, the same
ordered pair may start a new encounter (again ``risk_steps`` steps of risk).

**Role of A**, fixed at k0 (Rule 13(d)), tested in this order, with θ = ``abaft_beam`` [112.5°]:

1. ``overtaking`` — |α| > θ (A comes up from more than 22.5° abaft B's beam);
2. ``stand_on``, being overtaken — |β| > θ;
3. ``head_on`` — |β| ≤ ``head_on_sector`` and |α| ≤ ``head_on_sector`` [13°] (Rule 14(b));
4. ``give_way`` — 0° ≤ β ≤ θ (B on A's starboard side, Rule 15);
5. ``stand_on``, crossing — otherwise.

**Verdict.** A's course at onset is where it steadies if it centres its helm: ψ_ref = ψ_A,k0 +
``course_lead`` [2 s] × wrap(ψ_A,k0 − ψ_A,k0−1) (the rate term is 0 when A's track does not reach k0 − 1).
Turns are δψ_k = wrap(ψ_A,k − ψ_ref), positive to starboard. Course checks start at k_s = k0 +
``check_delay`` [4]; a check whose steps are empty does not apply. An encounter is compliant when none of
these violations applies (:data:`VIOLATION_NAMES`, in this order):

============================  ==================================  ==============================================
violation                     roles                               when
============================  ==================================  ==============================================
``collision``                 all                                 min r over the window ≤ ``collision_distance``
                                                                  [13 m]
``too_close``                 give_way, head_on, overtaking       r_cpa < ``safe_distance`` [26 m]
``crossed_ahead``             give_way, overtaking                at a step k in (k0, k_cpa], A crosses B's course
                                                                  line ahead of B: with e_j = u_j × (p_A,j −
                                                                  p_B,j) (u_j B's heading unit vector),
                                                                  e_{k−1}·e_k < 0 or e_{k−1} ≠ 0 = e_k, and
                                                                  (p_A,k − p_B,k)·u_k > 0
``starboard_to_starboard``    head_on                             β at k_cpa > 0 (Rule 14(a): port to port)
``no_starboard_turn``         head_on                             max δψ over [k0, k_cpa] < ``min_starboard_turn``
                                                                  [10°]
``turned_to_port``            head_on, stand_on (crossing)        min δψ over [k_s, k_cpa] < −``max_port_turn``
                                                                  [10°]
``course_changed``            stand_on                            |δψ_k| > ``course_tolerance`` [10°] at a step k
                                                                  in [k_s, min(k_cpa, k_rel − 1)]
``speed_changed``             stand_on                            |s_A,k − s_A,k0| > ``speed_tolerance`` [0.5 m/s]
                                                                  at a step k in [k0, min(k_cpa, k_rel − 1)]
============================  ==================================  ==============================================

k_rel, the stand-on ship's release, is the first step of the window at which either the give-way ship is
plainly not keeping out of the way (TCPA ≤ ``release_tcpa`` [15 s] and DCPA < ``release_dcpa`` [26 m]:
Rule 17(a)(ii), 17(b)), or A has a duty to keep out of the way of a third ship (the step lies in the window
of an encounter of A in the role give_way, head_on or overtaking); without one, k_rel = k_cpa + 1.

**Figures** (:func:`compliance_summary`). Compliance = compliant / judged encounters over all four roles
(stand-on counts); also per role, the count of each violation and the number of encounters. Pairs that never
reach an onset are not judged.

**One judge, online and offline.** :class:`JudgeTracker` is the only implementation. It takes one step of E
batched worlds at a time, so the same code judges recorded tracks (:func:`judge_tracks`, the evaluation) and
charges the reward of a running world (``EpisodeConfig.colreg_penalty``). A violation is charged at the step
it becomes certain, never later and never before:

- ``collision`` and ``too_close`` at the first step r falls under the distance;
- a violation of a step k (a crossing ahead, a turn to port, a stand-on ship's course or speed change) once
  k ≤ k_cpa is certain: at step k itself while the ships are closing (k is a new smallest distance), else at
  the next step that brings a new smallest distance (never, if none comes: k was after the CPA). A stand-on
  ship's change must also precede its release, which a third-ship duty can move back by up to
  ``risk_steps`` − 1 steps (its onset is known ``risk_steps`` − 1 steps late): while a pair of A with a third
  ship has a run of risk that could still become such an onset at or before k, the charge waits (at most
  ``risk_steps`` − 1 steps);
- ``starboard_to_starboard`` and ``no_starboard_turn`` when the window closes, the CPA then being known.

So the violations charged over an episode are exactly those of the encounters :func:`judge_tracks` finds in
that episode's tracks.

The tracker's step is two compiled kernels (:func:`_write_step`, the geometry of every pair and the runs of
risk; :func:`_judge_step`, the encounters); the per-pair quantities, roles and risk are the kernels of
:mod:`marine_pz.core.geometry`, re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.core.geometry import (
    at_risk,
    closing_quantities,
    is_at_risk,
    pair_geometry,
    pair_quantities,
    pair_step_of,
    role_codes,
    role_of,
    rules_classes,
)
from marine_pz.core.jit import DEG, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar

__all__ = [
    "ROLE_NAMES",
    "VIOLATION_NAMES",
    "EncounterRecord",
    "JudgeTracker",
    "JudgedEncounters",
    "at_risk",
    "closing_quantities",
    "compliance_summary",
    "judge_tracks",
    "pair_geometry",
    "pair_quantities",
    "role_codes",
    "rules_classes",
    "violation_names",
]

ROLE_NAMES = ("give_way", "stand_on", "head_on", "overtaking")
"""The four roles an own ship can have in an encounter."""
VIOLATION_NAMES = ("collision", "too_close", "crossed_ahead", "starboard_to_starboard", "no_starboard_turn",
                   "turned_to_port", "course_changed", "speed_changed")  # fmt: skip
"""The violations, in SPEC §10's order; violation i is bit ``1 << i`` of the tracker's bit masks."""
COLLISION, TOO_CLOSE, CROSSED_AHEAD, STARBOARD_TO_STARBOARD, NO_STARBOARD_TURN, TURNED_TO_PORT, COURSE_CHANGED, \
    SPEED_CHANGED = (1 << i for i in range(len(VIOLATION_NAMES)))  # fmt: skip

ROLE_OF_CODE = (None, "overtaking", "stand_on", "head_on", "give_way", "stand_on")
SITUATION_OF_CODE = (None, "overtaking", "overtaking", "head_on", "crossing", "crossing")
_APPLIES = np.array(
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
_DUTY = np.array([False, True, False, True, True, False])
"""Role codes with a duty to keep out of the way (give-way, head-on, overtaking)."""
_STAND_ON = np.array([False, False, True, False, False, True])
_NEVER = np.iinfo(np.int64).max // 4
"""A step that never comes (an unset first step, or no release)."""
_POPCOUNT = np.array([bin(i).count("1") for i in range(1 << len(VIOLATION_NAMES))], dtype=np.int32)
_PAIR = ("r", "beta", "alpha", "tcpa", "dcpa", "cross", "ahead", "role", "contig")
"""Per-pair quantities of each step kept in the ring (the last ``risk_steps + 1`` steps)."""
_OWN = ("heading", "speed", "own_ok")
_RUNNING = ("active", "closing", "role", "k0", "k_end", "psi_ref", "speed0", "min_r", "k_cpa", "beta_cpa",
            "first_cross", "first_port", "first_stbd", "first_course", "first_speed", "k_rel", "charged",
            "r0", "beta0", "alpha0", "tcpa0", "dcpa0")  # fmt: skip
_INT = {"role": np.int8, "charged": np.int16, "k0": np.int64, "k_end": np.int64, "k_cpa": np.int64,
        "first_cross": np.int64, "first_port": np.int64, "first_stbd": np.int64, "first_course": np.int64,
        "first_speed": np.int64, "k_rel": np.int64}  # fmt: skip


def violation_names(bits: int) -> tuple[str, ...]:
    """The names of the violations in a bit mask, in :data:`VIOLATION_NAMES` order."""
    return tuple(name for i, name in enumerate(VIOLATION_NAMES) if int(bits) >> i & 1)


def violation_count(bits: np.ndarray) -> np.ndarray:
    """The number of violations in each bit mask of an integer array."""
    return _POPCOUNT[bits]


@dataclass(frozen=True)
class JudgedEncounters:
    """Encounters the tracker finished judging in one step, one entry each (1-D arrays, steps as global
    indices of the tracker's steps)."""

    env: np.ndarray
    own: np.ndarray
    """Index of the own ship among the judged ships (its ship index: judged ships come first)."""
    other: np.ndarray
    """Ship index of the other ship."""
    role: np.ndarray
    """Role code (``ROLE_OF_CODE``)."""
    onset: np.ndarray
    end: np.ndarray
    cpa_step: np.ndarray
    cpa_distance: np.ndarray
    cpa_bearing: np.ndarray
    release_step: np.ndarray
    """k_rel where a release came before the end of the window, else -1."""
    violations: np.ndarray
    """Bit mask of the violations (``VIOLATION_NAMES``)."""
    onset_distance: np.ndarray
    onset_bearing: np.ndarray
    onset_aspect: np.ndarray
    """α at onset: the bearing of the own ship from the other's bow (deg)."""
    onset_tcpa: np.ndarray
    onset_dcpa: np.ndarray

    def __len__(self) -> int:
        return int(self.env.size)

    @staticmethod
    def concatenate(parts: Sequence[JudgedEncounters]) -> JudgedEncounters:
        return JudgedEncounters(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                                   for f in fields(JudgedEncounters)})  # fmt: skip


@dataclass(frozen=True)
class StepVerdicts:
    """What one :meth:`JudgeTracker.update` returns."""

    charged: np.ndarray
    """``(E, J, N)`` int16 bit masks of the violations that became certain at this step."""
    closed: JudgedEncounters
    """The encounters whose judgement finished at this step."""

    def counts(self) -> np.ndarray:
        """``(E, J)`` number of violations charged to each own ship at this step."""
        return violation_count(self.charged).sum(axis=-1)


class JudgeTracker:
    """The running encounters of E worlds with J judged ships among N ships (the judged ships first).

    Args:
        n_envs, n_own, n_ships: E, J and N.
        config: the judge's numbers.
        jump: a ship whose position moves farther than this in one step breaks its track (m); half the arena.
    """

    def __init__(self, n_envs: int, n_own: int, n_ships: int, config: JudgeConfig, jump: float = np.inf) -> None:
        if not isinstance(config, JudgeConfig):
            raise TypeError(f"config must be a JudgeConfig, got {type(config).__name__}")
        E, J, N = self.shape = (int(n_envs), int(n_own), int(n_ships))
        if not 0 <= J <= N:
            raise ValueError(f"n_own must be in [0, n_ships], got {n_own} for {n_ships} ships")
        self.config, self.jump = config, float(jump)
        self._ring = config.risk_steps + 1  # steps kept: an onset's risk_steps and the step before it
        self._not_self = ~np.eye(J, N, dtype=bool)
        self.t = -1
        R = self._ring
        self.pair = {k: np.zeros((R, E, J, N), _ring_kind(k)) for k in _PAIR}
        self.own = {k: np.zeros((R, E, J), bool if k == "own_ok" else np.float64) for k in _OWN}
        self.duty = np.zeros((R, E, J), dtype=bool)  # steps covered by a duty window of each own ship
        self.run = np.zeros((E, J, N), dtype=np.int64)  # consecutive steps of risk up to the last step
        self.prev_xy = np.zeros((E, N, 2))
        self.prev_present = np.zeros((E, N), dtype=bool)
        self.broke = np.ones((E, N), dtype=bool)  # each ship's track does not reach back to the step before
        for name in _RUNNING:
            setattr(self, name, np.zeros((E, J, N), _INT.get(name, bool if name in ("active", "closing") else
                                                              np.float64)))  # fmt: skip

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of every array and the step counter."""
        out = {name: getattr(self, name).copy() for name in (*_RUNNING, "duty", "run", "prev_xy", "prev_present",
                                                             "broke")}  # fmt: skip
        out.update({f"pair_{k}": v.copy() for k, v in self.pair.items()})
        out.update({f"own_{k}": v.copy() for k, v in self.own.items()})
        out["t"] = np.array(self.t)
        return out

    def load_state_dict(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore a :meth:`state_dict`; every array must be there with this tracker's shape."""
        current = self.state_dict()
        missing = sorted(set(current) - set(state))
        if missing:
            raise ValueError(f"judge state lacks {', '.join(missing)}")
        for name, now in current.items():
            value = np.asarray(state[name])
            if value.shape != now.shape:
                raise ValueError(f"judge state {name!r} has shape {value.shape}, expected {now.shape}")
            value = value.astype(now.dtype, copy=True)
            if name.startswith("pair_"):
                self.pair[name[5:]] = value
            elif name.startswith("own_"):
                self.own[name[4:]] = value
            elif name == "t":
                self.t = int(value)
            else:
                setattr(self, name, value)

    # ------------------------------------------------------------------ stepping
    def update(
        self,
        state: np.ndarray,
        present: np.ndarray,
        leaving: np.ndarray | None = None,
        fresh: np.ndarray | None = None,
    ) -> StepVerdicts:
        """Take the next step of every world.

        Args:
            state: ``(E, N, 4)`` x, y (m), heading (deg), speed (m/s) of the ships at this step.
            present: ``(E, N)`` bool, the ships in the world at this step.
            leaving: ``(E, N)`` bool, ships present now that will not be at the next step (their windows end
                here); None: none.
            fresh: ``(E, N)`` bool, ships whose track starts anew at this step (a break); None: none.

        Returns:
            The violations charged at this step and the encounters judged in it.
        """
        self.t += 1
        self._write(state, present, fresh, advance=True)
        return self._judge(leaving)

    def restart(self, state: np.ndarray, present: np.ndarray, fresh: np.ndarray) -> None:
        """Replace the current step of the ships in ``fresh`` ((E, N) bool) by a new start (a world reset or a
        respawn after :meth:`update` of the step they ended in): their encounters are dropped and their tracks
        start here, present where ``present`` says; the other ships keep this step as :meth:`update` took it
        (their rows of ``state`` must be unchanged). Before the first :meth:`update`, an update of the whole
        step."""
        fresh = np.asarray(fresh, dtype=bool)
        present = np.where(fresh, present, self.prev_present) if self.t >= 0 else present
        if self.t < 0:
            self.update(state, present, fresh=fresh)
            return
        J = self.shape[1]
        touched = fresh[:, :J, None] | fresh[:, None, :]
        for name in ("active", "closing"):
            getattr(self, name)[touched] = False
        self.duty[:, fresh[:, :J]] = False
        self._write(state, present, fresh, advance=False)

    def _write(self, state: np.ndarray, present: np.ndarray, fresh: np.ndarray | None, advance: bool) -> None:
        """The geometry of the current step into the ring, and the runs of risk (:func:`_write_step`)."""
        (E, J, N), cfg = self.shape, self.config
        state = np.asarray(state, dtype=np.float64)
        present = np.asarray(present, dtype=bool)
        if state.shape != (E, N, 4) or present.shape != (E, N):
            raise ValueError(f"state must be {(E, N, 4)} and present {(E, N)}, got {state.shape}, {present.shape}")
        state = np.ascontiguousarray(state)
        x, y = state[..., 0], state[..., 1]
        # numpy's arctangent for the bearings, over all pairs at once (the compiled one may differ in the last bit)
        bearing = np.degrees(np.arctan2(x[:, None, :] - x[:, :J, None], y[:, None, :] - y[:, :J, None]))
        ring, own = self.pair, self.own
        _write_step(self.t, self._ring, advance, state, present, np.zeros((E, N), bool) if fresh is None else
                    np.asarray(fresh, dtype=bool), fresh is not None, bearing, self.jump, _constants(cfg),
                    self.prev_xy, self.prev_present, self.broke, self.run, ring["r"], ring["beta"], ring["alpha"],
                    ring["tcpa"], ring["dcpa"], ring["cross"], ring["ahead"], ring["role"], ring["contig"],
                    own["heading"], own["speed"], own["own_ok"])  # fmt: skip

    def _judge(self, leaving: np.ndarray | None) -> StepVerdicts:
        """Judge the current step (:func:`_judge_step`): the violations that became certain, and the encounters
        whose judgement finished."""
        E, _, N = self.shape
        charged, done = np.empty(self.shape, np.int16), np.empty(self.shape, bool)
        ring, own = self.pair, self.own
        leaving = np.zeros((E, N), bool) if leaving is None else np.asarray(leaving, dtype=bool)
        _judge_step(self.t, self._ring, _constants(self.config), leaving, ring["r"], ring["beta"], ring["alpha"],
                    ring["tcpa"], ring["dcpa"], ring["cross"], ring["ahead"], ring["role"], ring["contig"],
                    own["heading"], own["speed"], own["own_ok"], self.duty, self.run, self.active, self.closing,
                    self.role, self.k0, self.k_end, self.psi_ref, self.speed0, self.min_r, self.k_cpa,
                    self.beta_cpa, self.first_cross, self.first_port, self.first_stbd, self.first_course,
                    self.first_speed, self.k_rel, self.charged, self.r0, self.beta0, self.alpha0, self.tcpa0,
                    self.dcpa0, charged, done)  # fmt: skip
        return StepVerdicts(charged=charged, closed=self._closed(done))

    def _closed(self, done: np.ndarray) -> JudgedEncounters:
        e, j, n = np.nonzero(done)
        released = self.k_rel[done]
        return JudgedEncounters(
            env=e, own=j, other=n, role=self.role[done].astype(np.int64), onset=self.k0[done], end=self.k_end[done],
            cpa_step=self.k_cpa[done], cpa_distance=self.min_r[done], cpa_bearing=self.beta_cpa[done],
            release_step=np.where(_STAND_ON[self.role[done]] & (released <= self.k_end[done]), released, -1),
            violations=self.charged[done],
            onset_distance=self.r0[done], onset_bearing=self.beta0[done], onset_aspect=self.alpha0[done],
            onset_tcpa=self.tcpa0[done], onset_dcpa=self.dcpa0[done],
        )  # fmt: skip


def _ring_kind(name: str) -> type:
    return {"ahead": bool, "contig": bool, "role": np.int8}.get(name, np.float64)


_CONSTANTS = ("encounter_range", "risk_tcpa", "risk_dcpa", "risk_steps", "head_on_sector", "abaft_beam",
              "collision_distance", "safe_distance", "course_lead", "check_delay", "min_starboard_turn",
              "max_port_turn", "course_tolerance", "speed_tolerance", "release_tcpa", "release_dcpa")  # fmt: skip
(_RANGE, _RISK_TCPA, _RISK_DCPA, _RISK_STEPS, _SECTOR, _ABAFT, _COLLISION_D, _SAFE_D, _LEAD, _DELAY, _MIN_STBD,
 _MAX_PORT, _COURSE_TOL, _SPEED_TOL, _RELEASE_TCPA, _RELEASE_DCPA) = range(len(_CONSTANTS))  # fmt: skip


def _constants(cfg: JudgeConfig) -> np.ndarray:
    """The numbers of a :class:`JudgeConfig` as float64, in :data:`_CONSTANTS` order (the kernels' ``p``)."""
    return np.array([float(getattr(cfg, name)) for name in _CONSTANTS])


@kernel
def _write_step(t, R, advance, state, present, fresh, has_fresh, bearing, jump, p, prev_xy, prev_present, broke, run,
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
                risk = valid and is_at_risk(r, tcpa, dcpa, p[_RANGE], p[_RISK_TCPA], p[_RISK_DCPA])
                if advance:
                    steps = run[e, j, n] + 1 if contig else 1
                else:
                    steps = 1 if has_fresh and (fresh[e, j] or fresh[e, n]) else run[e, j, n]
                run[e, j, n] = steps if risk else 0
                ring_r[slot, e, j, n], ring_tcpa[slot, e, j, n], ring_dcpa[slot, e, j, n] = r, tcpa, dcpa
                ring_beta[slot, e, j, n], ring_alpha[slot, e, j, n] = beta, alpha
                ring_cross[slot, e, j, n], ring_ahead[slot, e, j, n] = cross, ahead
                ring_role[slot, e, j, n] = role_of(beta, alpha, p[_SECTOR], p[_ABAFT])
                ring_contig[slot, e, j, n] = contig
    for e in range(E):
        for n in range(N):
            prev_xy[e, n, 0], prev_xy[e, n, 1] = state[e, n, 0], state[e, n, 1]
            prev_present[e, n] = present[e, n]


@kernel
def _judge_step(t, R, p, leaving, ring_r, ring_beta, ring_alpha, ring_tcpa, ring_dcpa, ring_cross, ring_ahead,
                ring_role, ring_contig, own_heading, own_speed, own_ok, duty, run, active, closing, role, k0, k_end,
                psi_ref, speed0, min_r, k_cpa, beta_cpa, first_cross, first_port, first_stbd, first_course,
                first_speed, k_rel, charged_so_far, r0, beta0, alpha0, tcpa0, dcpa0, charged, done):  # fmt: skip
    """Judge step ``t`` of every running encounter (the module docstring's rules), in place: windows that no
    longer reach this step close at the step before; the pairs with ``risk_steps`` steps of risk open their
    encounter at its first (its steps since replayed); every open window takes this step; the duty windows of
    each own ship are noted; windows of ships ``leaving`` close here; stand-on ships are released by a duty.
    Writes the violations that became certain (``charged``, bit masks) and the encounters whose judgement is
    done (``done``: closed and no charge left waiting), which leave the running ones."""
    E, J, N = run.shape
    L = int(p[_RISK_STEPS])
    slot = t % R
    live = np.empty(N, np.bool_)
    new = np.empty(N, np.bool_)
    for e in range(E):
        for j in range(J):
            opened = False
            for n in range(N):
                if active[e, j, n] and not closing[e, j, n]:
                    if not (ring_contig[slot, e, j, n] and ring_r[slot, e, j, n] <= p[_RANGE]):
                        closing[e, j, n] = True  # the window ended at the step before
                        k_end[e, j, n] = t - 1
                new[n] = not active[e, j, n] and run[e, j, n] >= L
                if new[n]:  # found risk_steps - 1 steps after its onset: open it there, replay the steps since
                    opened = True
                    _open(
                        e,
                        j,
                        n,
                        t - L + 1,
                        t,
                        R,
                        p,
                        ring_r,
                        ring_beta,
                        ring_alpha,
                        ring_tcpa,
                        ring_dcpa,
                        ring_cross,
                        ring_ahead,
                        ring_role,
                        own_heading,
                        own_speed,
                        own_ok,
                        active,
                        closing,
                        role,
                        k0,
                        psi_ref,
                        speed0,
                        min_r,
                        k_cpa,
                        beta_cpa,
                        first_cross,
                        first_port,
                        first_stbd,
                        first_course,
                        first_speed,
                        k_rel,
                        charged_so_far,
                        r0,
                        beta0,
                        alpha0,
                        tcpa0,
                        dcpa0,
                    )
                live[n] = active[e, j, n] and not closing[e, j, n]
                if live[n]:
                    _accumulate(e, j, n, t, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, ring_cross, ring_ahead,
                                own_heading, own_speed, k0, psi_ref, speed0, min_r, k_cpa, beta_cpa, first_cross,
                                first_port, first_stbd, first_course, first_speed, k_rel)  # fmt: skip
            # The steps in a duty window of the own ship (a new window's back to its onset).
            in_duty, new_duty = False, False
            for n in range(N):
                if live[n] and _DUTY[role[e, j, n]]:
                    in_duty = True
                    new_duty |= new[n]
            duty[slot, e, j] = in_duty
            if opened and new_duty:
                for s in range(t - L + 1, t):
                    duty[s % R, e, j] = True
            for n in range(N):
                if live[n] and (leaving[e, j] or leaving[e, n]):
                    closing[e, j, n] = True
                    k_end[e, j, n] = t
            # A stand-on ship is released at the first step of its window in a duty window (those of the last
            # risk_steps steps may have changed at this step).
            for n in range(N):
                if active[e, j, n] and _STAND_ON[role[e, j, n]]:
                    last = k_end[e, j, n] if closing[e, j, n] else t
                    for s in range(max(t - L + 1, 0), t + 1):
                        if duty[s % R, e, j] and k0[e, j, n] <= s <= last:
                            k_rel[e, j, n] = min(k_rel[e, j, n], s)
            # The earliest step at which a duty encounter may still turn out to have started (a run of risk
            # shorter than risk_steps with a ship to keep clear of at the run's first step).
            pending = _NEVER
            for n in range(N):
                steps = run[e, j, n]
                if not active[e, j, n] and 1 <= steps < L and not (leaving[e, j] or leaving[e, n]):
                    start = t - steps + 1
                    if _DUTY[ring_role[start % R, e, j, n]]:
                        pending = min(pending, start)
            for n in range(N):
                if not active[e, j, n]:  # no encounter: nothing charged, nothing to close
                    charged[e, j, n], done[e, j, n] = 0, False
                    continue
                bits = _violations(e, j, n, t, L, pending, p, active, closing, role, min_r, k_cpa, beta_cpa,
                                   first_cross, first_port, first_stbd, first_course, first_speed,
                                   k_rel)  # fmt: skip
                charged[e, j, n] = bits & ~charged_so_far[e, j, n]
                charged_so_far[e, j, n] |= bits
                waiting = False
                if _STAND_ON[role[e, j, n]]:
                    for step in (first_course[e, j, n], first_speed[e, j, n]):
                        waiting |= (step <= k_cpa[e, j, n] and step < k_rel[e, j, n]
                                    and not _release_known(step, t, L, pending))  # fmt: skip
                done[e, j, n] = closing[e, j, n] and not waiting
                if done[e, j, n]:
                    active[e, j, n] = False
                    closing[e, j, n] = False


@kernel
def _open(e, j, n, start, t, R, p, ring_r, ring_beta, ring_alpha, ring_tcpa, ring_dcpa, ring_cross, ring_ahead,
          ring_role, own_heading, own_speed, own_ok, active, closing, role, k0, psi_ref, speed0, min_r, k_cpa,
          beta_cpa, first_cross, first_port, first_stbd, first_course, first_speed, k_rel, charged_so_far, r0, beta0,
          alpha0, tcpa0, dcpa0):  # fmt: skip
    """Start the encounter of pair (e, j, n) at step ``start`` and replay the steps from there to the one before
    ``t``. The own ship's course at onset is where it steadies if it centres its helm."""
    s0, before = start % R, (start - 1) % R
    heading = own_heading[s0, e, j]
    rate = wrap180_scalar(heading - own_heading[before, e, j]) if own_ok[s0, e, j] else 0.0
    active[e, j, n], closing[e, j, n] = True, False
    role[e, j, n], k0[e, j, n] = ring_role[s0, e, j, n], start
    psi_ref[e, j, n], speed0[e, j, n] = heading + p[_LEAD] * rate, own_speed[s0, e, j]
    min_r[e, j, n], k_cpa[e, j, n], beta_cpa[e, j, n] = np.inf, start, 0.0
    first_cross[e, j, n] = first_port[e, j, n] = first_stbd[e, j, n] = _NEVER
    first_course[e, j, n] = first_speed[e, j, n] = k_rel[e, j, n] = _NEVER
    charged_so_far[e, j, n] = 0
    r0[e, j, n], beta0[e, j, n], alpha0[e, j, n] = ring_r[s0, e, j, n], ring_beta[s0, e, j, n], ring_alpha[s0, e, j, n]
    tcpa0[e, j, n], dcpa0[e, j, n] = ring_tcpa[s0, e, j, n], ring_dcpa[s0, e, j, n]
    for s in range(start, t):
        _accumulate(e, j, n, s, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, ring_cross, ring_ahead, own_heading,
                    own_speed, k0, psi_ref, speed0, min_r, k_cpa, beta_cpa, first_cross, first_port, first_stbd,
                    first_course, first_speed, k_rel)  # fmt: skip


@kernel
def _accumulate(e, j, n, s, R, p, ring_r, ring_beta, ring_tcpa, ring_dcpa, ring_cross, ring_ahead, own_heading,
                own_speed, k0, psi_ref, speed0, min_r, k_cpa, beta_cpa, first_cross, first_port, first_stbd,
                first_course, first_speed, k_rel):  # fmt: skip
    """Fold step ``s`` into the running encounter of pair (e, j, n): the CPA so far, the first step of each
    one-step violation, the release by the give-way ship's failure."""
    c, b = s % R, (s - 1) % R
    r = ring_r[c, e, j, n]
    if r < min_r[e, j, n]:
        min_r[e, j, n], k_cpa[e, j, n], beta_cpa[e, j, n] = r, s, ring_beta[c, e, j, n]
    turn = wrap180_scalar(own_heading[c, e, j] - psi_ref[e, j, n])
    e0, e1 = ring_cross[b, e, j, n], ring_cross[c, e, j, n]
    crossing = e0 * e1 < 0 or (e0 != 0 and e1 == 0)
    if s > k0[e, j, n] and crossing and ring_ahead[c, e, j, n] and first_cross[e, j, n] == _NEVER:
        first_cross[e, j, n] = s
    checked = s >= k0[e, j, n] + p[_DELAY]
    if checked and turn < -p[_MAX_PORT] and first_port[e, j, n] == _NEVER:
        first_port[e, j, n] = s
    if turn >= p[_MIN_STBD] and first_stbd[e, j, n] == _NEVER:
        first_stbd[e, j, n] = s
    if checked and abs(turn) > p[_COURSE_TOL] and first_course[e, j, n] == _NEVER:
        first_course[e, j, n] = s
    if abs(own_speed[c, e, j] - speed0[e, j, n]) > p[_SPEED_TOL] and first_speed[e, j, n] == _NEVER:
        first_speed[e, j, n] = s
    if ring_tcpa[c, e, j, n] <= p[_RELEASE_TCPA] and ring_dcpa[c, e, j, n] < p[_RELEASE_DCPA]:
        k_rel[e, j, n] = min(k_rel[e, j, n], s)


@kernel
def _release_known(step, t, L, pending):
    """Whether no duty window can still be found to cover ``step``."""
    return t >= step + L - 1 or pending > step


@kernel
def _violations(e, j, n, t, L, pending, p, active, closing, role, min_r, k_cpa, beta_cpa, first_cross, first_port,
                first_stbd, first_course, first_speed, k_rel):  # fmt: skip
    """The bit mask of the violations of pair (e, j, n) certain at step ``t`` (SPEC §10's table), 0 when it has
    no encounter running."""
    if not active[e, j, n]:
        return 0
    cpa = k_cpa[e, j, n]
    bits = 0
    if min_r[e, j, n] <= p[_COLLISION_D]:
        bits |= COLLISION
    if min_r[e, j, n] < p[_SAFE_D]:
        bits |= TOO_CLOSE
    if first_cross[e, j, n] <= cpa:
        bits |= CROSSED_AHEAD
    if first_port[e, j, n] <= cpa:
        bits |= TURNED_TO_PORT
    step = first_course[e, j, n]
    if step <= cpa and step < k_rel[e, j, n] and _release_known(step, t, L, pending):
        bits |= COURSE_CHANGED
    step = first_speed[e, j, n]
    if step <= cpa and step < k_rel[e, j, n] and _release_known(step, t, L, pending):
        bits |= SPEED_CHANGED
    if closing[e, j, n] and beta_cpa[e, j, n] > 0:
        bits |= STARBOARD_TO_STARBOARD
    if closing[e, j, n] and first_stbd[e, j, n] > cpa:
        bits |= NO_STARBOARD_TURN
    return bits & _APPLIES[role[e, j, n]]


# ---------------------------------------------------------------------- records
@dataclass(frozen=True)
class EncounterRecord:
    """One judged encounter, from the own ship's point of view (steps index the tracks' rows)."""

    own: str
    """The judged ship."""
    other: str
    """The other ship."""
    role: str
    """``give_way``, ``stand_on``, ``head_on`` or ``overtaking``, fixed at onset."""
    situation: str
    """``crossing``, ``head_on`` or ``overtaking`` (a ``stand_on`` ship is crossed or overtaken)."""
    onset: int
    """k0, the first of the steps of risk that started the encounter."""
    end: int
    """k1, the window's last step."""
    cpa_step: int
    cpa_distance: float
    """r_cpa (m)."""
    cpa_bearing: float
    """β at the CPA (deg, starboard positive)."""
    release_step: int | None
    """k_rel of a stand-on ship released inside the window; None otherwise."""
    violations: tuple[str, ...]
    """The violations (``VIOLATION_NAMES`` order); empty when compliant."""
    compliant: bool
    onset_distance: float
    onset_bearing: float
    """β at onset (deg)."""
    onset_aspect: float
    """α at onset: the bearing of the own ship from the other's bow (deg)."""
    onset_tcpa: float
    onset_dcpa: float
    env: int = 0
    """The world of a batch (0 for :func:`judge_tracks`)."""

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["violations"] = list(self.violations)
        return out


def encounter_records(closed: JudgedEncounters, names: Sequence[str], offset: int = 0) -> list[EncounterRecord]:
    """:class:`EncounterRecord` objects of the tracker's judged encounters, ships named by ``names`` (ship
    order) and steps shifted by ``-offset``."""
    out = []
    for k in range(len(closed)):
        code, bits = int(closed.role[k]), int(closed.violations[k])
        release = int(closed.release_step[k])
        out.append(
            EncounterRecord(
                own=names[int(closed.own[k])], other=names[int(closed.other[k])], role=ROLE_OF_CODE[code],
                situation=SITUATION_OF_CODE[code], onset=int(closed.onset[k]) - offset,
                end=int(closed.end[k]) - offset, cpa_step=int(closed.cpa_step[k]) - offset,
                cpa_distance=float(closed.cpa_distance[k]), cpa_bearing=float(closed.cpa_bearing[k]),
                release_step=None if release < 0 else release - offset, violations=violation_names(bits),
                compliant=bits == 0, onset_distance=float(closed.onset_distance[k]),
                onset_bearing=float(closed.onset_bearing[k]), onset_aspect=float(closed.onset_aspect[k]),
                onset_tcpa=float(closed.onset_tcpa[k]), onset_dcpa=float(closed.onset_dcpa[k]),
                env=int(closed.env[k]),
            )
        )  # fmt: skip
    return out


def judge_tracks(
    tracks: Mapping[str, Any], judged: Sequence[str] | None = None, size: float = 350.0, **judge_fields: Any
) -> list[EncounterRecord]:
    """Judge the encounters of recorded tracks (SPEC §10; the definitions are in this module's docstring).

    Args:
        tracks: ship name -> ``(T, 4)`` array of x, y (m), heading (deg, nautical), speed (m/s) per 1 s step;
            rows of NaN where the ship is absent. Every track has the same T.
        judged: the ships whose duties are judged (default: all); the others are only their targets.
        size: the arena's side (m): a position jump of more than half of it between two steps breaks a track.
        **judge_fields: fields of :class:`~marine_pz.core.config.JudgeConfig`.

    Returns:
        The encounters, ordered by onset, then own and other ship (in ``tracks`` order).

    Raises:
        TypeError: an unknown judge field.
        ValueError: a bad judge value, a track of the wrong shape, a row partly NaN or with an infinite value,
            a ``judged`` name not in ``tracks``.
    """
    config = JudgeConfig.from_fields(**judge_fields)
    if not isinstance(tracks, Mapping) or not tracks:
        raise ValueError("tracks must be a non-empty mapping of ship name -> (T, 4) array")
    if isinstance(size, bool) or not isinstance(size, (int, float)) or not np.isfinite(size) or size <= 0:
        raise ValueError(f"size must be a positive number, got {size!r}")
    names = list(tracks)
    arrays = {name: _check_track(name, tracks[name]) for name in names}
    lengths = {len(a) for a in arrays.values()}
    if len(lengths) != 1:
        raise ValueError(f"every track must have the same number of steps, got {sorted(lengths)}")
    judged = names if judged is None else list(judged)
    unknown = [name for name in judged if name not in arrays]
    if unknown:
        raise ValueError(f"judged ship(s) {unknown} not in tracks; ships are {names}")
    if len(set(judged)) != len(judged):
        raise ValueError(f"judged names a ship twice: {judged}")
    order = judged + [name for name in names if name not in judged]
    state = np.stack([arrays[name] for name in order], axis=1)  # (T, N, 4)
    present = ~np.isnan(state[..., 0])
    leaving = present & ~np.concatenate([present[1:], np.zeros_like(present[:1])])
    state = np.nan_to_num(state)
    tracker = JudgeTracker(1, len(judged), len(order), config, jump=0.5 * float(size))
    closed = [tracker.update(state[t][None], present[t][None], leaving[t][None]).closed for t in range(len(state))]
    records = encounter_records(JudgedEncounters.concatenate(closed), order)
    rank = {name: i for i, name in enumerate(names)}
    return sorted(records, key=lambda e: (e.onset, rank[e.own], rank[e.other]))


def _check_track(name: str, track: Any) -> np.ndarray:
    arr = np.asarray(track, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4 or len(arr) == 0:
        raise ValueError(f"track {name!r} must be a (T, 4) array of x, y, heading, speed, got shape {arr.shape}")
    nan = np.isnan(arr)
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    if partial.any():
        raise ValueError(f"track {name!r}: row {int(np.flatnonzero(partial)[0])} is partly NaN (absent rows are all "
                         "NaN)")  # fmt: skip
    if np.isinf(arr).any():
        raise ValueError(f"track {name!r}: row {int(np.flatnonzero(np.isinf(arr).any(axis=1))[0])} is infinite")
    return arr


def compliance_summary(records: Sequence[EncounterRecord]) -> dict[str, Any]:
    """The judge's figures (percentages 0-100; None where there is no encounter to count).

    Returns:
        ``colreg_compliance`` (compliant / judged encounters, every role), ``compliance_by_role``
        (``{role: {"compliance": %, "encounters": n}}`` for the four roles), ``violations`` (the count of each
        violation, every name present) and ``encounters`` (the number judged).
    """
    unknown = {r.role for r in records} - set(ROLE_NAMES)
    if unknown:
        raise ValueError(f"unknown role(s) {sorted(unknown)}; roles are {ROLE_NAMES}")
    by_role = {}
    for role in ROLE_NAMES:
        part = [r for r in records if r.role == role]
        by_role[role] = {"compliance": _pct(sum(r.compliant for r in part), len(part)), "encounters": len(part)}
    counts = dict.fromkeys(VIOLATION_NAMES, 0)
    for r in records:
        for name in r.violations:
            counts[name] += 1
    return {
        "colreg_compliance": _pct(sum(r.compliant for r in records), len(records)),
        "compliance_by_role": by_role,
        "violations": counts,
        "encounters": len(records),
    }


def _pct(hits: int, total: int) -> float | None:
    return 100.0 * hits / total if total else None
