"""The judge's tracker: one step of E batched worlds at a time, the encounter state
(:mod:`marine_pz.rules.encounters`) and then the verdicts (:mod:`marine_pz.rules.verdicts`) on it.

The same code judges recorded tracks (:func:`marine_pz.rules.judge_tracks`, the evaluation) and charges the
reward of a running world (``EpisodeConfig.colreg_penalty``); the charging rules are in :mod:`marine_pz.rules`'s
docstring.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.rules.encounters import Encounters
from marine_pz.rules.geometry import STANDS_ON
from marine_pz.rules.verdicts import MARK_FIELDS, judge_step, violation_count

__all__ = ["JudgeTracker", "JudgedEncounters", "StepVerdicts"]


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
    """Role code (``marine_pz.rules.geometry.ROLE_OF_CODE``)."""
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
    """The running encounters of E worlds with J judged ships among N ships (the judged ships first), and
    their verdicts.

    Args:
        n_envs, n_own, n_ships: E, J and N.
        config: the judge's numbers.
        jump: a ship whose position moves farther than this in one step breaks its track (m); half the arena.

    Attributes:
        encounters: the :class:`~marine_pz.rules.encounters.Encounters` state, which the verdicts read.
        t: the index of the last step taken (-1 before the first).
    """

    def __init__(self, n_envs: int, n_own: int, n_ships: int, config: JudgeConfig, jump: float = np.inf) -> None:
        if not isinstance(config, JudgeConfig):
            raise TypeError(f"config must be a JudgeConfig, got {type(config).__name__}")
        self.shape = (int(n_envs), int(n_own), int(n_ships))
        if not 0 <= self.shape[1] <= self.shape[2]:
            raise ValueError(f"n_own must be in [0, n_ships], got {n_own} for {n_ships} ships")
        self.config = config
        self.encounters = Encounters(*self.shape, config, jump)
        self.marks = {name: np.zeros(self.shape, kind) for name, kind in MARK_FIELDS.items()}
        self.t = -1
        self._no_closed: JudgedEncounters | None = None

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of every array and the step counter."""
        out = self.encounters.state_dict()
        out.update({name: value.copy() for name, value in self.marks.items()})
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
            if name == "t":
                self.t = int(value)
            elif name in self.marks:
                self.marks[name] = value
            else:
                self.encounters.load(name, value)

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
        self.encounters.write(self.t, state, present, fresh, advance=True)
        return self._judge(leaving)

    def restart(self, state: np.ndarray, present: np.ndarray, fresh: np.ndarray) -> None:
        """Replace the current step of the ships in ``fresh`` ((E, N) bool) by a new start (a world reset or a
        respawn after :meth:`update` of the step they ended in): their encounters are dropped and their tracks
        start here, present where ``present`` says; the other ships keep this step as :meth:`update` took it
        (their rows of ``state`` must be unchanged). Before the first :meth:`update`, an update of the whole
        step."""
        fresh = np.asarray(fresh, dtype=bool)
        present = np.where(fresh, present, self.encounters.prev_present) if self.t >= 0 else present
        if self.t < 0:
            self.update(state, present, fresh=fresh)
            return
        self.encounters.drop(fresh)
        self.encounters.write(self.t, state, present, fresh, advance=False)

    def _judge(self, leaving: np.ndarray | None) -> StepVerdicts:
        """Judge the current step: the encounters' step, then the verdicts (:func:`judge_step`): the violations
        that became certain, and the encounters whose judgement finished, which leave the running ones."""
        enc, m = self.encounters, self.marks
        new, live, pending = enc.step(self.t, leaving)
        charged, done = np.empty(self.shape, np.int16), np.empty(self.shape, bool)
        judge_step(self.t, enc.ring, enc.p, enc.pair["cross"], enc.pair["ahead"], enc.own["heading"],
                   enc.own["speed"], new, live, pending, enc.active, enc.closing, enc.role, enc.k0, enc.psi_ref,
                   enc.speed0, enc.min_r, enc.k_cpa, enc.beta_cpa, enc.k_rel, m["first_cross"], m["first_port"],
                   m["first_stbd"], m["first_course"], m["first_speed"], m["charged"], charged, done)  # fmt: skip
        closed = self._closed(done)
        enc.retire(done)
        return StepVerdicts(charged=charged, closed=closed)

    def _closed(self, done: np.ndarray) -> JudgedEncounters:
        if not done.any():  # most steps close nothing: one empty record, without a gather per field
            if self._no_closed is None:
                self._no_closed = self._gather(done)
            return self._no_closed
        return self._gather(done)

    def _gather(self, done: np.ndarray) -> JudgedEncounters:
        enc = self.encounters
        e, j, n = np.nonzero(done)
        released = enc.k_rel[done]
        return JudgedEncounters(
            env=e, own=j, other=n, role=enc.role[done].astype(np.int64), onset=enc.k0[done], end=enc.k_end[done],
            cpa_step=enc.k_cpa[done], cpa_distance=enc.min_r[done], cpa_bearing=enc.beta_cpa[done],
            release_step=np.where(STANDS_ON[enc.role[done]] & (released <= enc.k_end[done]), released, -1),
            violations=self.marks["charged"][done],
            onset_distance=enc.r0[done], onset_bearing=enc.beta0[done], onset_aspect=enc.alpha0[done],
            onset_tcpa=enc.tcpa0[done], onset_dcpa=enc.dcpa0[done],
        )  # fmt: skip
