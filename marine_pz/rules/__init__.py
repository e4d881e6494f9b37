"""The COLREGs as law (SPEC §10): from tracks alone, did each ship obey Rules 13-17 in each encounter that
involved a risk of collision (Rules 7-8)?

The judge never reads the grid's COLREG classes (SPEC §6, the paper's perception reading): it judges any
tracks — this simulator's, another simulator's, recorded AIS — and cannot be gamed by the encoding. Every
number below is a field of :class:`~marine_pz.core.config.JudgeConfig` (default in brackets). This layer never
imports perception: the grid's rules reading (:mod:`marine_pz.perception.rules_reading`) reads the Rules, not
the reverse.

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

**The modules.** :mod:`~marine_pz.rules.geometry`: the pair quantities, roles and risk (scalar kernels, with
array forms). :mod:`~marine_pz.rules.encounters`: the per-pair encounter state kept step by step — the ring of
the last steps, the runs of risk, onset, role, ψ_ref and s_ref, the window, the CPA, the release and the duty
windows — which the verdicts read and a shield of the duties can read. :mod:`~marine_pz.rules.verdicts`: the
violations of SPEC §10's table and when each becomes certain. :mod:`~marine_pz.rules.tracker`: the step of
both. :mod:`~marine_pz.rules.records`: the judged encounters as records, :func:`judge_tracks` and the
figures.
"""

from marine_pz.rules.encounters import Encounters
from marine_pz.rules.geometry import (
    ROLE_NAMES,
    ROLE_OF_CODE,
    SITUATION_OF_CODE,
    at_risk,
    closing_quantities,
    pair_geometry,
    pair_quantities,
    role_codes,
)
from marine_pz.rules.records import EncounterRecord, compliance_summary, encounter_records, judge_tracks
from marine_pz.rules.tracker import JudgedEncounters, JudgeTracker, StepVerdicts
from marine_pz.rules.verdicts import VIOLATION_NAMES, violation_count, violation_names

__all__ = [
    "ROLE_NAMES",
    "ROLE_OF_CODE",
    "SITUATION_OF_CODE",
    "VIOLATION_NAMES",
    "EncounterRecord",
    "Encounters",
    "JudgeTracker",
    "JudgedEncounters",
    "StepVerdicts",
    "at_risk",
    "closing_quantities",
    "compliance_summary",
    "encounter_records",
    "judge_tracks",
    "pair_geometry",
    "pair_quantities",
    "role_codes",
    "violation_count",
    "violation_names",
]
