"""COLREG encounters of every (agent, moving ship) pair, followed step by step and judged.

One implementation serves the COLREG compliance evaluation (:mod:`marine_pz.eval.colregs_compliance`, which
documents the definitions: start, end, CPA, side at CPA, crossings of the other's track, risk at the start,
heading change and the verdicts) and the optional COLREG reward of the world
(``EpisodeConfig.colreg_penalty``), which penalises every encounter judged non-compliant. The evaluation
judges an encounter at its end, at the closest approach of the whole encounter; the reward judges it as soon
as its first closest approach is past (``verdict_at_cpa``), so that the penalty follows the manoeuvre it
judges within a step instead of when the ships have separated beyond the horizon.

:class:`EncounterTracker` holds the running encounter of every ``(env, agent, ship)`` pair as ``(E, A, N)``
arrays; :meth:`EncounterTracker.update` takes one step of all environments at once and returns the
encounters judged in it as flat arrays (:class:`ClosedEncounters`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from marine_pz.core.colregs import GIVE_WAY, HEAD_ON, NONE, OVERTAKING, wrap180

__all__ = ["JUDGED", "NOT_JUDGED", "VIOLATION", "ClosedEncounters", "EncounterTracker"]

VIOLATION, JUDGED, NOT_JUDGED = 0, 1, -1
"""Verdict codes of :attr:`ClosedEncounters.verdict`: non-compliant, compliant, not judged (stand-on)."""


@dataclass(frozen=True)
class ClosedEncounters:
    """The encounters that ended in one :meth:`EncounterTracker.update`, one entry each (1-D arrays)."""

    env: np.ndarray
    agent: np.ndarray
    other: np.ndarray
    code: np.ndarray
    """COLREG class code at the start."""
    start_step: np.ndarray
    cpa_step: np.ndarray
    end_step: np.ndarray
    start_distance: np.ndarray
    bearing_at_start: np.ndarray
    dcpa_at_start: np.ndarray
    cpa_distance: np.ndarray
    bearing_at_cpa: np.ndarray
    crossed_ahead: np.ndarray
    crossed_astern: np.ndarray
    crossed_ahead_by_cpa: np.ndarray
    """A crossing ahead of the other's bow from the start up to CPA: the one the give-way verdict counts."""
    heading_change: np.ndarray
    verdict: np.ndarray
    """``JUDGED`` (compliant), ``VIOLATION`` or ``NOT_JUDGED`` (stand-on)."""

    def __len__(self) -> int:
        return int(self.env.size)

    @staticmethod
    def concatenate(parts: list[ClosedEncounters]) -> ClosedEncounters:
        return ClosedEncounters(
            **{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(ClosedEncounters)}
        )


_RUNNING = ("active", "code", "start", "start_d", "start_bearing", "dcpa", "start_heading", "min_d", "min_t",
            "bearing", "turn_run", "turn_at_min", "ahead", "astern", "ahead_at_min", "judged", "penalised", "prev_lx",
            "prev_ly", "prev_xy")  # fmt: skip
_KINDS = {"active": bool, "code": np.int64, "start": np.int64, "min_t": np.int64, "ahead": bool, "astern": bool,
          "ahead_at_min": bool, "judged": bool, "penalised": bool}  # fmt: skip


class EncounterTracker:
    """The running encounters of E environments with A agents among N moving ships (agents first).

    Args:
        n_envs, n_agents, n_ships: E, A and N.
        horizon: an encounter starts within and ends beyond this distance (m).
        jump: a ship that moves farther than this in one step has wrapped around the edge (m).
        safe_distance: smallest compliant CPA of give-way and overtaking encounters (m).
        verdict_at_cpa: judge each encounter as soon as its first closest approach is past (the first step
            at which the pair's distance exceeds its running minimum), or at its end if that comes first; a
            give-way encounter judged compliant then is judged again, non-compliant, at the step a closer
            approach follows a crossing ahead of the stand-on ship after all (the crossing is then before the
            encounter's CPA, as the evaluation counts it). The encounter still runs to its end (no new one
            starts for the pair before), and none is judged non-compliant twice. False (the evaluation):
            judge each encounter once, at its end, with the CPA the closest approach of the whole encounter.
    """

    def __init__(
        self,
        n_envs: int,
        n_agents: int,
        n_ships: int,
        *,
        horizon: float,
        jump: float,
        safe_distance: float,
        verdict_at_cpa: bool = False,
    ) -> None:
        self.shape = (E, A, N) = (int(n_envs), int(n_agents), int(n_ships))
        self.horizon, self.jump, self.safe = float(horizon), float(jump), float(safe_distance)
        self.verdict_at_cpa = bool(verdict_at_cpa)
        self._not_self = ~np.eye(A, N, dtype=bool)
        self.t = 0
        for name in _RUNNING:
            shape = (E, N, 2) if name == "prev_xy" else self.shape
            setattr(self, name, np.zeros(shape, _KINDS.get(name, np.float64)))

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of every running array and the step counter (for checkpoints)."""
        return {**{name: getattr(self, name).copy() for name in _RUNNING}, "t": np.array(self.t)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        missing = [name for name in (*_RUNNING, "t") if name not in state]
        if missing:
            raise ValueError(f"encounter state lacks {', '.join(missing)} (saved by an older marine_pz?)")
        for name in _RUNNING:
            current, value = getattr(self, name), np.asarray(state[name])
            if value.shape != current.shape:
                raise ValueError(f"encounter state {name!r} has shape {value.shape}, expected {current.shape}")
            setattr(self, name, value.astype(current.dtype, copy=True))
        self.t = int(np.asarray(state["t"]))

    def reset(
        self,
        env_mask: np.ndarray | None = None,
        state: np.ndarray | None = None,
        present: np.ndarray | None = None,
        codes: np.ndarray | None = None,
    ) -> None:
        """Forget the running encounters of the environments in ``env_mask`` ((E,) bool; all if None) and,
        given their first step (``state``, ``present``, ``codes`` as in :meth:`update`), start the encounters
        of that step: what :meth:`update` does with the first step of a record."""
        mask = np.ones(self.shape[0], dtype=bool) if env_mask is None else np.asarray(env_mask, dtype=bool)
        self.active[mask] = False
        if state is None:
            return
        A = self.shape[1]
        state = np.asarray(state, dtype=np.float64)
        g = _geometry(state, A)
        pair = present[:, :A, None] & present[:, None, :] & self._not_self & mask[:, None, None]
        self._begin(pair & (codes != NONE) & (g["dist"] <= self.horizon), codes, g, self.t)
        self.prev_lx[mask], self.prev_ly[mask], self.prev_xy[mask] = g["lx"][mask], g["ly"][mask], state[mask, :, :2]

    # ------------------------------------------------------------------ stepping
    def update(
        self, state: np.ndarray, present: np.ndarray, codes: np.ndarray, leaving: np.ndarray | None = None
    ) -> ClosedEncounters:
        """Take one step of every environment.

        Args:
            state: ``(E, N, 4)`` x, y (m), heading (deg), speed (m/s) of the moving ships at this step.
            present: ``(E, N)`` bool, ships in the world at this step (an agent is, at the step its episode
                ends).
            codes: ``(E, A, N)`` COLREG codes of the pairs from each agent's point of view at this step.
            leaving: ``(E, N)`` bool, ships present now that will not be at the next step (their encounters
                end here); None: none.

        Returns:
            The encounters judged in this step: those a wrap ended at the step before, those whose ships
            separated beyond the horizon, those of the leaving ships and, with ``verdict_at_cpa``, those
            whose first closest approach was the step before or whose give-way ship crossed ahead after it.
        """
        t, A = self.t, self.shape[1]
        state = np.asarray(state, dtype=np.float64)
        pair = present[:, :A, None] & present[:, None, :] & self._not_self
        closed = []
        if t > 0:
            step = state[..., :2] - self.prev_xy
            jumped = np.hypot(step[..., 0], step[..., 1]) > self.jump
            moved = jumped[:, :A, None] | jumped[:, None, :]
        else:
            moved = np.zeros(self.shape, dtype=bool)
        go = self.active & pair & ~moved
        closed.append(self._close(self.active & ~go, t - 1))
        g = _geometry(state, A)
        if go.any():
            self._advance(go, g, t)
            if self.verdict_at_cpa:
                closed.append(self._judge(go & ~self.judged & (g["dist"] > self.min_d), t))
                late = go & self.judged & ~self.penalised & (self.code == GIVE_WAY) & self.ahead_at_min
                closed.append(self._judge(late, t))
            closed.append(self._close(go & (g["dist"] > self.horizon), t))
        new = ~self.active & pair & (codes != NONE) & (g["dist"] <= self.horizon)
        self._begin(new, codes, g, t)
        if leaving is not None and leaving.any():
            gone = leaving[:, :A, None] | leaving[:, None, :]
            closed.append(self._close(self.active & gone, t))
        self.prev_lx, self.prev_ly, self.prev_xy = g["lx"], g["ly"], state[..., :2].copy()
        self.t = t + 1
        return ClosedEncounters.concatenate(closed)

    def _advance(self, go: np.ndarray, g: dict[str, np.ndarray], t: int) -> None:
        """Update the running encounters ``go`` (present at the previous step and at ``t``) with step ``t``."""
        # Crossings of the other's course line since the previous step.
        p, c = self.prev_lx, g["lx"]
        crossed = go & ((p * c < 0) | ((c == 0) & (p != 0)))
        denom = np.where(crossed, p - c, 1.0)
        ly = self.prev_ly + (p / denom) * (g["ly"] - self.prev_ly)
        self.ahead |= crossed & (ly > 0)
        self.astern |= crossed & (ly <= 0)
        turn = np.abs(wrap180(g["own_heading"] - self.start_heading))
        self.turn_run = np.where(go, np.maximum(self.turn_run, turn), self.turn_run)
        closer = go & (g["dist"] < self.min_d)
        self.min_d = np.where(closer, g["dist"], self.min_d)
        self.min_t = np.where(closer, t, self.min_t)
        self.bearing = np.where(closer, g["bearing"], self.bearing)
        self.turn_at_min = np.where(closer, self.turn_run, self.turn_at_min)
        self.ahead_at_min = np.where(closer, self.ahead, self.ahead_at_min)

    def _begin(self, new: np.ndarray, codes: np.ndarray, g: dict[str, np.ndarray], t: int) -> None:
        """Start encounters for the pairs ``new`` at step ``t``."""
        self.active |= new
        self.code = np.where(new, codes, self.code)
        self.start = np.where(new, t, self.start)
        self.start_d = np.where(new, g["dist"], self.start_d)
        self.start_bearing = np.where(new, g["bearing"], self.start_bearing)
        self.dcpa = np.where(new, g["dcpa"], self.dcpa)
        self.start_heading = np.where(new, g["own_heading"], self.start_heading)
        self.min_d = np.where(new, g["dist"], self.min_d)
        self.min_t = np.where(new, t, self.min_t)
        self.bearing = np.where(new, g["bearing"], self.bearing)
        for arr in (self.turn_run, self.turn_at_min):
            arr[new] = 0.0
        for arr in (self.ahead, self.astern, self.ahead_at_min, self.judged, self.penalised):
            arr[new] = False

    def _close(self, mask: np.ndarray, end: int) -> ClosedEncounters:
        """End the running encounters selected by ``mask`` at step ``end``; the verdicts of those not yet
        judged."""
        out = self._judge(mask & ~self.judged, end)
        self.active &= ~mask
        return out

    def _judge(self, mask: np.ndarray, end: int) -> ClosedEncounters:
        """The verdicts of the running encounters selected by ``mask``, as of step ``end``."""
        e, a, j = np.nonzero(mask)
        code, min_d, bearing = self.code[mask], self.min_d[mask], self.bearing[mask]
        ahead_by_cpa = self.ahead_at_min[mask]
        verdict = np.full(e.size, NOT_JUDGED, dtype=np.int8)
        verdict[code == HEAD_ON] = bearing[code == HEAD_ON] < 0  # port to port
        verdict[code == GIVE_WAY] = ~ahead_by_cpa[code == GIVE_WAY] & (min_d[code == GIVE_WAY] >= self.safe)
        verdict[code == OVERTAKING] = min_d[code == OVERTAKING] >= self.safe
        self.judged |= mask
        self.penalised[mask] |= verdict == VIOLATION
        out = ClosedEncounters(
            env=e, agent=a, other=j, code=code, start_step=self.start[mask], cpa_step=self.min_t[mask],
            end_step=np.full(e.size, end, dtype=np.int64), start_distance=self.start_d[mask],
            bearing_at_start=self.start_bearing[mask], dcpa_at_start=self.dcpa[mask], cpa_distance=min_d,
            bearing_at_cpa=bearing, crossed_ahead=self.ahead[mask], crossed_astern=self.astern[mask],
            crossed_ahead_by_cpa=ahead_by_cpa, heading_change=self.turn_at_min[mask], verdict=verdict,
        )  # fmt: skip
        return out


def _geometry(state: np.ndarray, A: int) -> dict[str, np.ndarray]:
    """The ``(E, A, N)`` pair geometry of one ``(E, N, 4)`` step: distance, the other's relative bearing from
    the own bow (deg), the own ship in the other's ego frame (``lx`` to its starboard, ``ly`` ahead of it, m),
    the own heading and the straight-line DCPA from this step on (m)."""
    x, y, heading, speed = state[..., 0], state[..., 1], state[..., 2], state[..., 3]
    dx = x[:, None, :] - x[:, :A, None]  # other minus own, (E, A, N)
    dy = y[:, None, :] - y[:, :A, None]
    rad = np.deg2rad(heading)
    vx, vy = speed * np.sin(rad), speed * np.cos(rad)
    dvx, dvy = vx[:, None, :] - vx[:, :A, None], vy[:, None, :] - vy[:, :A, None]
    v2 = dvx * dvx + dvy * dvy
    tcpa = np.maximum(0.0, -(dx * dvx + dy * dvy) / np.where(v2 > 0, v2, 1.0))
    own = rad[:, :A, None]
    ex = dx * np.cos(own) - dy * np.sin(own)
    ey = dx * np.sin(own) + dy * np.cos(own)
    other = rad[:, None, :]
    return {
        "dist": np.hypot(dx, dy),
        "bearing": np.degrees(np.arctan2(ex, ey)),
        "lx": -dx * np.cos(other) + dy * np.sin(other),
        "ly": -dx * np.sin(other) - dy * np.cos(other),
        "own_heading": np.broadcast_to(heading[:, :A, None], dx.shape),
        "dcpa": np.hypot(dx + dvx * tcpa, dy + dvy * tcpa),
    }
