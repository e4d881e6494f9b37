"""The COLREG judge (SPEC §10) for the evaluation and for any tracks, and its command line.

The judge itself — the definitions, :class:`~marine_pz.rules.JudgeTracker`, :func:`judge_tracks` and
:func:`compliance_summary` — lives in :mod:`marine_pz.rules`, the one implementation the reward uses too.
This module adds the two ways tracks reach it from outside a running world:

- :func:`marine_pz.eval.protocol.judge_records`: the episodes ``run_episodes`` recorded (all worlds of the
  batch judged together, the agents as judged ships, the movers as their targets);
- :func:`read_tracks_csv` and this module's command, for recorded traffic, another simulator's output or AIS tracks
  projected to metres::

      python -m marine_pz.eval.judge TRACKS.csv [--json] [--size 350] [--judged A B ...] [--FIELD VALUE ...]

  ``TRACKS.csv`` is long-format with the columns ``t, ship, x, y, heading, speed`` (t in seconds, any sampling;
  x east and y north in metres, heading in nautical degrees, speed in m/s; other columns are ignored). Each
  ship's track is resampled to 1 s steps from the earliest ``t`` of the file: x, y and speed linearly, the
  heading on the circle (the shorter way between two samples); a ship is absent before its first and after
  its last sample (a gap between two samples is interpolated across). ``--FIELD VALUE`` sets a judge field
  (:class:`~marine_pz.core.config.JudgeConfig`, e.g. ``--safe_distance 30``). Steps in the output count
  seconds from that earliest ``t`` (printed as ``t0``). It prints one row per encounter, then the summary;
  with ``--json``, one JSON object (the summary's keys, ``t0`` and ``records``). A bad file ends the command
  with one line naming the row and the column, and exit status 2.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import sys
from os import PathLike
from typing import Any

import numpy as np

from marine_pz.core.config import JudgeConfig
from marine_pz.core.jit import wrap180_array as wrap180
from marine_pz.rules import ROLE_NAMES, VIOLATION_NAMES, EncounterRecord, compliance_summary, judge_tracks

__all__ = ["CSV_COLUMNS", "TracksError", "main", "read_tracks_csv"]

CSV_COLUMNS = ("t", "ship", "x", "y", "heading", "speed")


class TracksError(ValueError):
    """A tracks file that cannot be read; the message names the row and the column."""


def read_tracks_csv(path: str | PathLike) -> tuple[dict[str, np.ndarray], float]:
    """Read a long-format tracks file and resample it to 1 s steps (module docstring).

    Returns:
        ``(tracks, t0)``: ship name -> ``(T, 4)`` x, y, heading, speed (NaN rows where absent), in the order
        the ships first appear, and the time of step 0 (s).

    Raises:
        TracksError: a missing column, a value that is not a finite number (or a negative speed), a ship
            sampled twice at one time, an empty file; the message names the row (the file's line) and column.
    """
    name = str(path)
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames
            if not header:
                raise TracksError(f"{name}: empty file; expected the columns {', '.join(CSV_COLUMNS)}")
            header = [h.strip() for h in header]
            missing = [c for c in CSV_COLUMNS if c not in header]
            if missing:
                raise TracksError(f"{name}: row 1: missing column(s) {', '.join(map(repr, missing))}; "
                                  f"expected {', '.join(CSV_COLUMNS)}")  # fmt: skip
            reader.fieldnames = header
            samples: dict[str, dict[float, tuple[float, float, float, float]]] = {}
            for row in reader:
                line = reader.line_num
                ship = (row.get("ship") or "").strip()
                if not ship:
                    raise TracksError(f"{name}: row {line}, column 'ship': empty ship name")
                values = [_number(name, line, column, row.get(column)) for column in ("t", "x", "y", "heading",
                                                                                      "speed")]  # fmt: skip
                t = values[0]
                if values[4] < 0:
                    raise TracksError(f"{name}: row {line}, column 'speed': {row['speed']!r} is negative")
                own = samples.setdefault(ship, {})
                if t in own:
                    raise TracksError(f"{name}: row {line}, column 't': ship {ship!r} has a second sample at t={t:g}")
                own[t] = tuple(values[1:])
    except OSError as err:
        raise TracksError(f"{name}: cannot read: {err.strerror or err}") from err
    except (csv.Error, UnicodeDecodeError) as err:
        raise TracksError(f"{name}: not a CSV file: {err}") from err
    if not samples:
        raise TracksError(f"{name}: no rows after the header")
    t0 = min(min(own) for own in samples.values())
    t_end = max(max(own) for own in samples.values())
    grid = t0 + np.arange(math.floor(t_end - t0 + 1e-9) + 1, dtype=np.float64)
    return {ship: _resample(own, grid) for ship, own in samples.items()}, t0


def _number(name: str, line: int, column: str, text: str | None) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise TracksError(f"{name}: row {line}, column {column!r}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise TracksError(f"{name}: row {line}, column {column!r}: {text!r} is not a finite number")
    return value


def _resample(samples: dict[float, tuple[float, float, float, float]], grid: np.ndarray) -> np.ndarray:
    """One ship's samples at the grid times: linear in x, y and speed, the heading the shorter way round."""
    times = np.array(sorted(samples))
    values = np.array([samples[t] for t in times])  # (K, 4)
    heading = values[0, 2] + np.concatenate([[0.0], np.cumsum(wrap180(np.diff(values[:, 2])))])
    out = np.full((len(grid), 4), np.nan)
    inside = (grid >= times[0] - 1e-9) & (grid <= times[-1] + 1e-9)
    g = grid[inside]
    for k, column in enumerate((values[:, 0], values[:, 1], heading, values[:, 3])):
        out[inside, k] = np.interp(g, times, column)
    out[inside, 2] = np.mod(out[inside, 2], 360.0)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m marine_pz.eval.judge",
        description="Judge the COLREG compliance (SPEC §10) of the tracks in a long-format CSV file "
        f"(columns {', '.join(CSV_COLUMNS)}).",
    )
    p.add_argument("tracks", help="the CSV file")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--size", type=float, default=350.0,
                   help="arena side (m): a jump of more than half of it between two steps breaks a track")  # fmt: skip
    p.add_argument("--judged", nargs="+", metavar="SHIP", help="the ships whose duties are judged (default: all)")
    judge = p.add_argument_group("judge fields (SPEC §10; defaults in brackets)")
    for f in dataclasses.fields(JudgeConfig):
        kind = int if f.type in ("int", int) else float
        flags = [f"--{f.name}"] + ([f"--{f.name.replace('_', '-')}"] if "_" in f.name else [])
        judge.add_argument(*flags, dest=f.name, type=kind, default=None, metavar="VALUE", help=f"[{f.default}]")
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """The command; returns what ``--json`` prints."""
    args = build_parser().parse_args(argv)
    fields = {
        f.name: getattr(args, f.name) for f in dataclasses.fields(JudgeConfig) if getattr(args, f.name) is not None
    }
    try:
        tracks, t0 = read_tracks_csv(args.tracks)
        records = judge_tracks(tracks, judged=args.judged, size=args.size, **fields)
    except (TracksError, ValueError, TypeError) as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    summary = compliance_summary(records)
    result = {**summary, "t0": t0, "records": [r.to_dict() for r in records]}
    if args.json:
        print(json.dumps(result))
    else:
        print_records(records, summary, t0)
    return result


def print_records(records: list[EncounterRecord], summary: dict[str, Any], t0: float = 0.0) -> None:
    """One row per encounter, then the summary."""
    print(f"{'own':<12}{'other':<12}{'role':<12}{'onset':>7}{'cpa':>7}{'r_cpa m':>9}  violations")
    for r in records:
        print(f"{r.own:<12}{r.other:<12}{r.role:<12}{r.onset:>7}{r.cpa_step:>7}{r.cpa_distance:>9.1f}  "
              f"{', '.join(r.violations) or '-'}")  # fmt: skip
    print(f"steps count seconds from t0 = {t0:g} s")
    overall = summary["colreg_compliance"]
    print(f"COLREG compliance: {_pct(overall)} of {summary['encounters']} encounters")
    for role in ROLE_NAMES:
        part = summary["compliance_by_role"][role]
        print(f"  {role:<12}{_pct(part['compliance']):>8} ({part['encounters']})")
    for name in VIOLATION_NAMES:
        if summary["violations"][name]:
            print(f"  {name:<24}{summary['violations'][name]:>5}")


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} %"


if __name__ == "__main__":
    main()
