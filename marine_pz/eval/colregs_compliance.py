"""COLREG compliance of recorded trajectories: encounters, their closest point of approach, and a verdict.

The input is what :func:`marine_pz.eval.protocol.run_episodes` records with ``record=True``: per step ``t``,
``trajectories[t]`` ``(E, N, 4)`` (x, y, heading, speed of the N moving ships, agents first), ``alive[t]``
``(E, A)`` and ``classes[t]`` ``(E, A, N)`` (the COLREG code of each (agent, ship) pair from the agent's point
of view). Everything is judged per ordered pair (observer ``a``, other ship ``j``), ``a`` an agent (classes
are only known from the agents' points of view), ``j`` any other moving ship (agent or mover); a pair of two
agents is judged twice, once from each side. All environments and pairs are processed together, one step
at a time.

Definitions:

- **Present.** A mover is always present. An agent is present at step ``t`` when it is alive at ``t`` or was
  alive at ``t - 1``: the step at which an agent's episode ends records the position where it ended (its
  collision, its goal), which counts; after that the agent has left the world. A ship that moves more than
  half the arena in one step has wrapped around the edge (movers reappear on the opposite edge): the pair's
  encounter ends at the step before the jump, as if the ship had left.
- **Start.** The first step at which both ships are present, the pair's class is not ``NONE`` and their
  distance is at most the horizon (``config.grid.horizon``). The encounter keeps the class it had then.
- **End.** The first later step at which the distance exceeds the horizon again (the ships have separated),
  or the last step at which both are present (one ship finished, wrapped, or the records end), whichever
  comes first. After the end the pair may start a new encounter.
- **CPA.** The step of minimum distance in ``[start, end]`` (the first one on ties); ``cpa_distance`` is
  that distance (m).
- **Side at CPA.** The relative bearing ``β`` of the other ship from the own bow at the CPA step, in
  (-180, 180], clockwise (the ego frame has x to starboard, y ahead, as in :mod:`marine_pz.core.colregs`):
  ``"port"`` when ``β < 0``, else ``"starboard"``.
- **Crossing the other's track.** In the *other* ship's ego frame at each step (origin at its position, y
  along its heading, x to its starboard), the own ship is at ``(lx, ly)``. The own ship crosses the other's
  track (its course line, extended both ways) between two consecutive steps of the encounter when ``lx``
  changes sign (or becomes exactly 0); ``ly`` at the crossing is interpolated linearly in ``lx``. The
  crossing is *ahead* of the other ship when that ``ly > 0`` (in front of its bow), *astern* otherwise.
  ``crossed_ahead`` / ``crossed_astern``: some crossing of that kind in ``[start, end]``;
  ``crossed_ahead_by_cpa``: some crossing ahead in ``[start, cpa]`` (the crossing between the steps ``cpa - 1``
  and ``cpa`` included). An encounter is over at its CPA, so the give-way verdict counts only the crossings
  up to it (until session 14 it counted every crossing ahead): after the CPA the ships are opening, and a
  give-way ship that then heads for its goal across the other's course line, far ahead of a ship it has
  already passed, is not crossing ahead of it in the sense of Rule 15. (Passing astern, by contrast,
  typically completes after the CPA: on straight courses the own ship crosses the other's track astern after
  their closest approach, and ahead of it before.)
- **Risk at the start.** ``dcpa_at_start``: the distance at the closest point of approach the two ships
  would reach if both kept the course and speed they had at the start (straight lines; the classic DCPA).
  An encounter is *at risk* when it is below ``ComplianceConfig.risk_distance`` (default: the safe
  distance). The classes of SPEC §6 do not ask for a risk of collision (a reciprocal course anywhere in the
  front half-plane is ``head_on``, even 100 m to starboard, where the ships pass starboard to starboard by
  themselves), so :func:`summarize_compliance` also reports the figures restricted to encounters at risk.
- **Side at the start.** The relative bearing of the other ship from the own bow at the start step,
  ``bearing_at_start``, and ``side_at_start`` (``"port"`` when it is negative, else ``"starboard"``).
  :func:`summarize_compliance` splits the head-on figures by it: SPEC §6 makes a reciprocal course anywhere
  in the front half-plane ``head_on``, and a ship that starts on the starboard bow only passes port to port
  by crossing the other's bow.
- **Heading change.** ``max |wrap180(ψ_own(t) − ψ_own(start))|`` over ``t ∈ [start, cpa]`` (deg).

Verdicts, from the observer's point of view, with its class at the start:

- ``head_on`` (Rule 14): compliant when the other ship is on the own port side at CPA (port to port);
- ``give_way`` (Rules 15-16): compliant when the own ship does not cross ahead of the other ship before CPA
  (``crossed_ahead_by_cpa`` is False: it passes astern of it or never crosses its track) and
  ``cpa_distance >= safe_distance``;
- ``overtaking`` (Rule 13): compliant when ``cpa_distance >= safe_distance``;
- ``stand_on`` (Rule 17): not judged (``compliant`` is None, and it is left out of the overall figure);
  ``kept_course`` reports whether the heading change before CPA stayed below
  ``ComplianceConfig.stand_on_heading_change`` (default 10°).

``safe_distance`` defaults to twice the hitbox radius (``2 × config.world.hitbox_radius`` = 26 m).
:func:`summarize_compliance` turns a list of encounters into percentages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Real
from typing import Any

import numpy as np

from marine_pz.core.colregs import CLASS_NAMES
from marine_pz.core.config import EnvConfig
from marine_pz.core.encounters import NOT_JUDGED, ClosedEncounters, EncounterTracker

__all__ = [
    "DUTY_CLASSES",
    "HEAD_ON_BEARING_BINS",
    "ComplianceConfig",
    "Encounter",
    "judge_encounters",
    "judge_records",
    "summarize_compliance",
    "track_records",
]

DUTY_CLASSES = ("head_on", "give_way", "overtaking")
"""The classes with a duty to act, judged and counted in the overall compliance."""
_REPORTED = (*DUTY_CLASSES, "stand_on")
HEAD_ON_BEARING_BINS = ((0.0, 10.0), (10.0, 40.0), (40.0, 90.0))
"""Ranges of ``|bearing_at_start|`` (deg) in ``head_on_by_bearing_at_start``: the other ship nearly ahead (Rule
14(b): "ahead or nearly ahead"), on the bow, and broad on the bow; each range includes its lower edge, the last
also its upper one."""


@dataclass(frozen=True)
class ComplianceConfig:
    """Thresholds of the COLREG compliance evaluation."""

    safe_distance: float | None = None
    """Smallest compliant CPA distance for give-way and overtaking (m); None: twice the hitbox radius."""
    stand_on_heading_change: float = 10.0
    """A stand-on ship kept its course when its heading changed by less than this before CPA (deg)."""
    risk_distance: float | None = None
    """An encounter is at risk when its straight-line DCPA at the start is below this (m); None: the safe
    distance."""

    def __post_init__(self) -> None:
        value = self.safe_distance
        if value is not None and not _positive_number(value):
            raise ValueError(f"safe_distance must be a positive number or None, got {value!r}")
        value = self.risk_distance
        if value is not None and not _positive_number(value):
            raise ValueError(f"risk_distance must be a positive number or None, got {value!r}")
        value = self.stand_on_heading_change
        if not (_positive_number(value) and value <= 180.0):
            raise ValueError(f"stand_on_heading_change must be a number in (0, 180], got {value!r}")


def _positive_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, Real) and math.isfinite(value) and value > 0


@dataclass(frozen=True)
class Encounter:
    """One judged encounter of an (agent, other ship) pair, from the agent's point of view."""

    env: int
    """Environment index."""
    agent: int
    """The observer: index of the agent (``ship_<agent>``), also its moving-ship index."""
    other: int
    """Moving-ship index of the other ship (agents first, then movers)."""
    other_is_agent: bool
    """Whether the other ship is an agent (``other < n_agents``)."""
    colreg_class: str
    """The class at the start: ``head_on``, ``overtaking``, ``give_way`` or ``stand_on``."""
    start_step: int
    """First step of the encounter (index into the per-step records)."""
    cpa_step: int
    """Step of the closest point of approach."""
    end_step: int
    """Last step of the encounter."""
    start_distance: float
    """Distance at the start (m)."""
    bearing_at_start: float
    """Relative bearing of the other ship from the own bow at the start (deg, starboard positive)."""
    side_at_start: str
    """``"port"`` (``bearing_at_start`` < 0) or ``"starboard"``."""
    dcpa_at_start: float
    """Closest distance the two would reach on the straight courses and speeds they had at the start (m)."""
    at_risk: bool
    """``dcpa_at_start`` below the risk distance."""
    cpa_distance: float
    """Distance at CPA (m)."""
    bearing_at_cpa: float
    """Relative bearing of the other ship from the own bow at CPA (deg, starboard positive)."""
    side_at_cpa: str
    """``"port"`` (bearing < 0) or ``"starboard"``."""
    crossed_ahead: bool
    """The own ship crossed the other's course line ahead of its bow during the encounter."""
    crossed_astern: bool
    """The own ship crossed the other's course line astern of it during the encounter."""
    crossed_ahead_by_cpa: bool
    """The own ship crossed the other's course line ahead of its bow between the start and CPA (the crossing
    the give-way verdict counts)."""
    heading_change: float
    """Largest own heading change from the start up to CPA (deg)."""
    kept_course: bool
    """``heading_change`` below the stand-on threshold."""
    compliant: bool | None
    """The verdict; None for ``stand_on`` (reported, not judged)."""


def _check_inputs(
    trajectories: list[np.ndarray], alive: list[np.ndarray], classes: list[np.ndarray], n_agents: int
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Validate the per-step lists; returns them as arrays."""
    T = len(trajectories)
    if T == 0 or len(alive) != T or len(classes) != T:
        raise ValueError(
            "trajectories, alive and classes must be non-empty lists of one length, got "
            f"{len(trajectories)}, {len(alive)}, {len(classes)}"
        )
    traj = [np.asarray(s, dtype=np.float64) for s in trajectories]
    live = [np.asarray(s, dtype=bool) for s in alive]
    codes = [np.asarray(s) for s in classes]
    if traj[0].ndim != 3 or traj[0].shape[-1] != 4:
        raise ValueError(f"trajectories[t] must be (E, N, 4), got {traj[0].shape}")
    E, N, _ = traj[0].shape
    A = n_agents
    if isinstance(A, bool) or not isinstance(A, (int, np.integer)) or not 1 <= A <= N:
        raise ValueError(f"n_agents must be an integer in [1, {N}], got {n_agents!r}")
    for name, seq, shape in (("trajectories", traj, (E, N, 4)), ("alive", live, (E, A)), ("classes", codes, (E, A, N))):
        for t, arr in enumerate(seq):
            if arr.shape != shape:
                raise ValueError(f"{name}[{t}] must have shape {shape}, got {arr.shape}")
    return traj, live, codes


def _encounters(closed: ClosedEncounters, A: int, turn_max: float, risk: float) -> list[Encounter]:
    """:class:`Encounter` records of the tracker's closed encounters."""
    out = []
    for k in range(len(closed)):
        bearing, first = float(closed.bearing_at_cpa[k]), float(closed.bearing_at_start[k])
        verdict = int(closed.verdict[k])
        turn, dcpa, j = float(closed.heading_change[k]), float(closed.dcpa_at_start[k]), int(closed.other[k])
        out.append(
            Encounter(
                env=int(closed.env[k]),
                agent=int(closed.agent[k]),
                other=j,
                other_is_agent=j < A,
                colreg_class=str(CLASS_NAMES[int(closed.code[k])]),
                start_step=int(closed.start_step[k]),
                cpa_step=int(closed.cpa_step[k]),
                end_step=int(closed.end_step[k]),
                start_distance=float(closed.start_distance[k]),
                bearing_at_start=first,
                side_at_start="port" if first < 0 else "starboard",
                dcpa_at_start=dcpa,
                at_risk=dcpa < risk,
                cpa_distance=float(closed.cpa_distance[k]),
                bearing_at_cpa=bearing,
                side_at_cpa="port" if bearing < 0 else "starboard",
                crossed_ahead=bool(closed.crossed_ahead[k]),
                crossed_astern=bool(closed.crossed_astern[k]),
                crossed_ahead_by_cpa=bool(closed.crossed_ahead_by_cpa[k]),
                heading_change=turn,
                kept_course=turn < turn_max,
                compliant=None if verdict == NOT_JUDGED else bool(verdict),
            )
        )
    return out


def judge_encounters(
    trajectories: list[np.ndarray],
    alive: list[np.ndarray],
    classes: list[np.ndarray],
    n_agents: int,
    config: EnvConfig | None = None,
    safe_distance: float | None = None,
    *,
    compliance: ComplianceConfig | None = None,
) -> list[Encounter]:
    """Find and judge every encounter of recorded episodes (definitions in the module docstring).

    Args:
        trajectories: per step, ``(E, N, 4)`` x, y (m), heading (deg), speed (m/s) of the moving ships.
        alive: per step, ``(E, A)`` live agents.
        classes: per step, ``(E, A, N)`` COLREG codes (``marine_pz.core.colregs``) from each agent's view.
        n_agents: number of agents A (the first A moving ships).
        config: the environment config (horizon, hitbox radius, arena size); defaults if None.
        safe_distance: overrides ``compliance.safe_distance`` when given (m).
        compliance: the evaluation thresholds; defaults if None.

    Returns:
        The encounters, ordered by end step, then environment, agent and other ship.

    Raises:
        ValueError: inconsistent inputs, or an invalid ``safe_distance``.
    """
    config = config if config is not None else EnvConfig()
    if not isinstance(config, EnvConfig):
        raise TypeError(f"config must be an EnvConfig, got {type(config).__name__}")
    compliance = compliance if compliance is not None else ComplianceConfig()
    if safe_distance is not None:
        compliance = replace(compliance, safe_distance=safe_distance)
    safe = compliance.safe_distance
    safe = float(safe) if safe is not None else 2.0 * config.world.hitbox_radius
    risk = float(compliance.risk_distance) if compliance.risk_distance is not None else safe
    traj, live, codes = _check_inputs(trajectories, alive, classes, n_agents)
    A = int(n_agents)
    E, N, _ = traj[0].shape
    tracker = EncounterTracker(
        E, A, N, horizon=config.grid.horizon, jump=0.5 * config.world.arena_size, safe_distance=safe
    )
    closed = track_records(tracker, traj, live, codes)
    turn_max = compliance.stand_on_heading_change
    out = _encounters(closed, A, turn_max, risk)
    return sorted(out, key=lambda e: (e.end_step, e.env, e.agent, e.other))


def track_records(
    tracker: EncounterTracker, trajectories: list[np.ndarray], alive: list[np.ndarray], classes: list[np.ndarray]
) -> ClosedEncounters:
    """Drive a fresh ``tracker`` over recorded episodes (the inputs of :func:`judge_encounters`, already
    checked); every verdict it returns, in step order."""
    T, (E, N, _), A = len(trajectories), trajectories[0].shape, tracker.shape[1]
    present = np.ones((T + 1, E, N), dtype=bool)  # a mover is always present
    present[-1] = False  # the records end: every encounter still running ends at the last step
    for t in range(T):
        # An agent is present at the step its episode ends (the position where it ended counts).
        present[t, :, :A] = alive[t] | (alive[t - 1] if t > 0 else False)
    return ClosedEncounters.concatenate(
        [tracker.update(trajectories[t], present[t], classes[t], present[t] & ~present[t + 1]) for t in range(T)]
    )


def judge_records(
    records: Any,
    config: EnvConfig | None = None,
    safe_distance: float | None = None,
    *,
    compliance: ComplianceConfig | None = None,
) -> list[Encounter]:
    """:func:`judge_encounters` on an :class:`marine_pz.eval.protocol.EpisodeRecords` recorded with ``record=True``."""
    if not records.trajectories:
        raise ValueError("the records hold no trajectories: run the episodes with record=True")
    n_agents = int(np.asarray(records.alive[0]).shape[1])
    return judge_encounters(
        records.trajectories, records.alive, records.classes, n_agents, config, safe_distance, compliance=compliance
    )


def _pct(hits: int, total: int) -> float | None:
    return 100.0 * hits / total if total else None


def summarize_compliance(encounters: list[Encounter]) -> dict[str, Any]:
    """Compliance percentages (0-100) and encounter counts.

    ``colreg_compliance`` is compliant / judged over the duty classes (head-on, give-way, overtaking);
    ``compliance_by_class`` gives the same per class, and for ``stand_on`` the percentage of stand-on
    encounters in which the own ship kept its course (not part of the overall figure). A class without
    encounters (or no judged encounter at all) gives None. ``encounters`` counts each class, and ``total``
    counts all four. ``head_on_by_side_at_start`` splits the head-on encounters by the side the other
    ship was on at the start: ``{"port": {"compliance": %, "encounters": n}, "starboard": {...}}``, and
    ``head_on_by_bearing_at_start`` each side further by the other ship's bearing from the bow at the start
    (:data:`HEAD_ON_BEARING_BINS`): ``{"port": {"0-10": {"compliance": %, "encounters": n}, "10-40": ...,
    "40-90": ...}, "starboard": {...}}``. ``at_risk`` holds the same five entries for the encounters at risk
    only.
    """
    unknown = {e.colreg_class for e in encounters} - set(_REPORTED)
    if unknown:
        raise ValueError(f"unknown encounter class(es) {sorted(unknown)}; expected one of {_REPORTED}")
    summary = _rates(encounters)
    summary["at_risk"] = _rates([e for e in encounters if e.at_risk])
    return summary


def _rates(encounters: list[Encounter]) -> dict[str, Any]:
    by_class = {name: [e for e in encounters if e.colreg_class == name] for name in _REPORTED}
    judged = [e for name in DUTY_CLASSES for e in by_class[name]]
    rates = {name: _pct(sum(bool(e.compliant) for e in by_class[name]), len(by_class[name])) for name in DUTY_CLASSES}
    rates["stand_on"] = _pct(sum(e.kept_course for e in by_class["stand_on"]), len(by_class["stand_on"]))
    counts = {name: len(by_class[name]) for name in _REPORTED}
    counts["total"] = len(encounters)
    sides = {side: [e for e in by_class["head_on"] if e.side_at_start == side] for side in ("port", "starboard")}
    last = HEAD_ON_BEARING_BINS[-1][1]
    return {
        "colreg_compliance": _pct(sum(bool(e.compliant) for e in judged), len(judged)),
        "compliance_by_class": rates,
        "encounters": counts,
        "head_on_by_side_at_start": {side: _split(part) for side, part in sides.items()},
        "head_on_by_bearing_at_start": {
            side: {
                f"{lo:g}-{hi:g}": _split(
                    [e for e in part if lo <= abs(e.bearing_at_start) < hi or hi == last == abs(e.bearing_at_start)]
                )
                for lo, hi in HEAD_ON_BEARING_BINS
            }
            for side, part in sides.items()
        },
    }


def _split(part: list[Encounter]) -> dict[str, Any]:
    """Compliance and count of some encounters of one duty class."""
    return {"compliance": _pct(sum(bool(e.compliant) for e in part), len(part)), "encounters": len(part)}
