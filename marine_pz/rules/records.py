"""The records of judged encounters and the judge's figures: :func:`judge_tracks` over recorded tracks,
:class:`EncounterRecord` (one encounter from the own ship's point of view) and :func:`compliance_summary`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.rules.geometry import ROLE_NAMES, ROLE_OF_CODE, SITUATION_OF_CODE
from marine_pz.rules.tracker import JudgedEncounters, JudgeTracker
from marine_pz.rules.verdicts import VIOLATION_NAMES, violation_names

__all__ = ["EncounterRecord", "compliance_summary", "encounter_records", "judge_tracks"]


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
    """Judge the encounters of recorded tracks (SPEC §10; the definitions are in :mod:`marine_pz.rules`'s docstring).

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
