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
  ``crossed_ahead`` / ``crossed_astern``: some crossing of that kind in ``[start, end]``.
- **Risk at the start.** ``dcpa_at_start``: the distance at the closest point of approach the two ships
  would reach if both kept the course and speed they had at the start (straight lines; the classic DCPA).
  An encounter is *at risk* when it is below ``ComplianceConfig.risk_distance`` (default: the safe
  distance). The classes of SPEC §6 do not ask for a risk of collision (a reciprocal course anywhere in the
  front half-plane is ``head_on``, even 100 m to starboard, where the ships pass starboard to starboard by
  themselves), so :func:`summarize_compliance` also reports the figures restricted to encounters at risk.
- **Heading change.** ``max |wrap180(ψ_own(t) − ψ_own(start))|`` over ``t ∈ [start, cpa]`` (deg).

Verdicts, from the observer's point of view, with its class at the start:

- ``head_on`` (Rule 14): compliant when the other ship is on the own port side at CPA (port to port);
- ``give_way`` (Rules 15-16): compliant when the own ship never crosses ahead of the other ship (it passes
  astern of it or never crosses its track) and ``cpa_distance >= safe_distance``;
- ``overtaking`` (Rule 13): compliant when ``cpa_distance >= safe_distance``;
- ``stand_on`` (Rule 17): not judged (``compliant`` is None, and it is left out of the overall figure);
  ``kept_course`` reports whether the heading change before CPA stayed below
  ``ComplianceConfig.stand_on_heading_change`` (default 10°).

``safe_distance`` defaults to twice the hitbox radius (``2 × config.world.hitbox_radius`` = 26 m).
:func:`summarize_compliance` turns a list of encounters into percentages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Real
from typing import Any

import numpy as np

from marine_pz.core.colregs import CLASS_NAMES, GIVE_WAY, HEAD_ON, NONE, OVERTAKING, wrap180
from marine_pz.core.config import EnvConfig

__all__ = [
    "DUTY_CLASSES",
    "ComplianceConfig",
    "Encounter",
    "judge_encounters",
    "judge_records",
    "summarize_compliance",
]

DUTY_CLASSES = ("head_on", "give_way", "overtaking")
"""The classes with a duty to act, judged and counted in the overall compliance."""
_REPORTED = (*DUTY_CLASSES, "stand_on")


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
    heading_change: float
    """Largest own heading change from the start up to CPA (deg)."""
    kept_course: bool
    """``heading_change`` below the stand-on threshold."""
    compliant: bool | None
    """The verdict; None for ``stand_on`` (reported, not judged)."""


@dataclass
class _State:
    """The running encounter of every (env, agent, ship) pair, ``(E, A, N)`` arrays."""

    active: np.ndarray
    code: np.ndarray
    start: np.ndarray
    start_d: np.ndarray
    dcpa: np.ndarray
    start_heading: np.ndarray
    min_d: np.ndarray
    min_t: np.ndarray
    bearing: np.ndarray
    turn_run: np.ndarray
    turn_at_min: np.ndarray
    ahead: np.ndarray
    astern: np.ndarray

    @classmethod
    def empty(cls, shape: tuple[int, int, int]) -> _State:
        kinds = {"active": bool, "code": np.int64, "start": np.int64, "min_t": np.int64, "ahead": bool, "astern": bool}
        return cls(**{f.name: np.zeros(shape, kinds.get(f.name, np.float64)) for f in fields(cls)})


@dataclass(frozen=True)
class _Step:
    """Pair geometry of one step, ``(E, A, N)`` arrays."""

    dist: np.ndarray
    bearing: np.ndarray
    """Other ship's relative bearing from the own bow (deg)."""
    lx: np.ndarray
    """Own ship in the other's ego frame: to its starboard (m)."""
    ly: np.ndarray
    """Own ship in the other's ego frame: ahead of it (m)."""
    own_heading: np.ndarray
    dcpa: np.ndarray
    """Closest distance on straight courses from this step on (m)."""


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


def _geometry(state: np.ndarray, A: int) -> _Step:
    """The pair geometry of one ``(E, N, 4)`` step."""
    x, y, heading, speed = state[..., 0], state[..., 1], state[..., 2], state[..., 3]
    dx = x[:, None, :] - x[:, :A, None]  # other minus own, (E, A, N)
    dy = y[:, None, :] - y[:, :A, None]
    rad = np.deg2rad(heading)
    vx, vy = speed * np.sin(rad), speed * np.cos(rad)
    dvx, dvy = vx[:, None, :] - vx[:, :A, None], vy[:, None, :] - vy[:, :A, None]
    v2 = dvx * dvx + dvy * dvy
    tcpa = np.maximum(0.0, -(dx * dvx + dy * dvy) / np.where(v2 > 0, v2, 1.0))
    own = np.deg2rad(heading[:, :A, None])
    ex = dx * np.cos(own) - dy * np.sin(own)
    ey = dx * np.sin(own) + dy * np.cos(own)
    other = np.deg2rad(heading[:, None, :])
    # The own ship relative to the other, in the other's ego frame.
    lx = -dx * np.cos(other) + dy * np.sin(other)
    ly = -dx * np.sin(other) - dy * np.cos(other)
    return _Step(
        dist=np.hypot(dx, dy),
        bearing=np.degrees(np.arctan2(ex, ey)),
        lx=lx,
        ly=ly,
        own_heading=np.broadcast_to(heading[:, :A, None], dx.shape),
        dcpa=np.hypot(dx + dvx * tcpa, dy + dvy * tcpa),
    )


def _present(t: int, traj: list[np.ndarray], live: list[np.ndarray], A: int, jump: float) -> tuple[np.ndarray, ...]:
    """``(E, N)`` present ships at step ``t`` and ``(E, N)`` ships that jumped (wrapped) into step ``t``."""
    E, N, _ = traj[t].shape
    present = np.ones((E, N), dtype=bool)
    present[:, :A] = live[t] | (live[t - 1] if t > 0 else False)
    if t == 0:
        return present, np.zeros((E, N), dtype=bool)
    step = traj[t][..., :2] - traj[t - 1][..., :2]
    return present, np.hypot(step[..., 0], step[..., 1]) > jump


def _verdict(code: int, side: str, ahead: bool, cpa: float, safe: float) -> bool | None:
    if code == HEAD_ON:
        return side == "port"
    if code == GIVE_WAY:
        return (not ahead) and cpa >= safe
    if code == OVERTAKING:
        return cpa >= safe
    return None


def _close(
    s: _State, mask: np.ndarray, end: int, A: int, safe: float, turn_max: float, risk: float, out: list[Encounter]
) -> None:
    """Turn the running encounters selected by ``mask`` into :class:`Encounter` records ending at ``end``."""
    for e, a, j in np.argwhere(mask):
        k = (e, a, j)
        code = int(s.code[k])
        side = "port" if s.bearing[k] < 0 else "starboard"
        cpa, ahead, turn = float(s.min_d[k]), bool(s.ahead[k]), float(s.turn_at_min[k])
        out.append(
            Encounter(
                env=int(e),
                agent=int(a),
                other=int(j),
                other_is_agent=bool(j < A),
                colreg_class=str(CLASS_NAMES[code]),
                start_step=int(s.start[k]),
                cpa_step=int(s.min_t[k]),
                end_step=int(end),
                start_distance=float(s.start_d[k]),
                dcpa_at_start=float(s.dcpa[k]),
                at_risk=bool(s.dcpa[k] < risk),
                cpa_distance=cpa,
                bearing_at_cpa=float(s.bearing[k]),
                side_at_cpa=side,
                crossed_ahead=ahead,
                crossed_astern=bool(s.astern[k]),
                heading_change=turn,
                kept_course=turn < turn_max,
                compliant=_verdict(code, side, ahead, cpa, safe),
            )
        )
    s.active &= ~mask


def _advance(s: _State, go: np.ndarray, g: _Step, prev: _Step, t: int) -> None:
    """Update the running encounters ``go`` (present at ``t - 1`` and ``t``) with step ``t``."""
    # Crossings of the other's course line between t - 1 and t.
    p, c = prev.lx, g.lx
    crossed = go & ((p * c < 0) | ((c == 0) & (p != 0)))
    denom = np.where(crossed, p - c, 1.0)
    ly = prev.ly + (p / denom) * (g.ly - prev.ly)
    s.ahead |= crossed & (ly > 0)
    s.astern |= crossed & (ly <= 0)
    turn = np.abs(wrap180(g.own_heading - s.start_heading))
    s.turn_run = np.where(go, np.maximum(s.turn_run, turn), s.turn_run)
    closer = go & (g.dist < s.min_d)
    s.min_d = np.where(closer, g.dist, s.min_d)
    s.min_t = np.where(closer, t, s.min_t)
    s.bearing = np.where(closer, g.bearing, s.bearing)
    s.turn_at_min = np.where(closer, s.turn_run, s.turn_at_min)


def _begin(s: _State, new: np.ndarray, code: np.ndarray, g: _Step, t: int) -> None:
    """Start encounters for the pairs ``new`` at step ``t``."""
    s.active |= new
    s.code = np.where(new, code, s.code)
    s.start = np.where(new, t, s.start)
    s.start_d = np.where(new, g.dist, s.start_d)
    s.dcpa = np.where(new, g.dcpa, s.dcpa)
    s.start_heading = np.where(new, g.own_heading, s.start_heading)
    s.min_d = np.where(new, g.dist, s.min_d)
    s.min_t = np.where(new, t, s.min_t)
    s.bearing = np.where(new, g.bearing, s.bearing)
    for arr in (s.turn_run, s.turn_at_min):
        arr[new] = 0.0
    for arr in (s.ahead, s.astern):
        arr[new] = False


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
    horizon, jump = config.grid.horizon, 0.5 * config.world.arena_size
    not_self = ~np.eye(A, N, dtype=bool)
    s = _State.empty((E, A, N))
    out: list[Encounter] = []
    prev: _Step | None = None
    for t in range(len(traj)):
        present, jumped = _present(t, traj, live, A, jump)
        pair = present[:, :A, None] & present[:, None, :] & not_self
        moved = jumped[:, :A, None] | jumped[:, None, :]
        go = s.active & pair & ~moved
        _close(s, s.active & ~go, t - 1, A, safe, compliance.stand_on_heading_change, risk, out)
        g = _geometry(traj[t], A)
        if prev is not None and go.any():
            _advance(s, go, g, prev, t)
            _close(s, go & (g.dist > horizon), t, A, safe, compliance.stand_on_heading_change, risk, out)
        new = ~s.active & pair & (codes[t] != NONE) & (g.dist <= horizon)
        _begin(s, new, codes[t], g, t)
        prev = g
    _close(s, s.active, len(traj) - 1, A, safe, compliance.stand_on_heading_change, risk, out)
    return out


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
    counts all four. ``at_risk`` holds the same three entries for the encounters at risk only.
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
    return {
        "colreg_compliance": _pct(sum(bool(e.compliant) for e in judged), len(judged)),
        "compliance_by_class": rates,
        "encounters": counts,
    }
