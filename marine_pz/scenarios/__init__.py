"""The scenario suite: explicit initial states in the :mod:`marine_pz.world.scenario` JSON format.

Two-ship encounters, one per COLREG class from ``ship_0``'s point of view (every mover keeps a ``constant``
course, so the encounters are reproducible):

- ``head_on``: a mover on the reciprocal course, dead ahead (Rule 14);
- ``crossing_give_way``: a mover converging from the starboard bow, ``ship_0`` gives way (Rules 15-16);
- ``crossing_stand_on``: a mover converging from the port bow, ``ship_0`` stands on (Rule 17);
- ``overtaking``: a slower mover dead ahead on the same course (Rule 13);

and multi-ship situations (paper Fig. 9): ``multi_three_ships`` (two agents crossing and a head-on mover)
and ``multi_dense`` (four agents, three movers, three static obstacles). Use them as
``marine_pz.parallel_env(scenario=scenario_path("head_on"))``.

The Imazu (1987) problem set, the 22 standard test situations with 1 to 3 target ships, is built as scenario dicts
by :func:`imazu` (:mod:`marine_pz.scenarios.imazu`): ``marine_pz.parallel_env(scenario=imazu(12))``.
"""

from __future__ import annotations

from pathlib import Path

from marine_pz.scenarios.imazu import IMAZU_CASES, IMAZU_DESCRIPTIONS, imazu

__all__ = ["IMAZU_CASES", "IMAZU_DESCRIPTIONS", "SCENARIO_DIR", "imazu", "list_scenarios", "scenario_path"]

SCENARIO_DIR = Path(__file__).resolve().parent
"""The folder of the suite's JSON files."""


def list_scenarios() -> list[str]:
    """The names of the suite's scenarios (file names without ``.json``), sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.json"))


def scenario_path(name: str) -> Path:
    """The JSON file of a scenario of the suite.

    Args:
        name: the scenario's name, e.g. ``"head_on"`` (a trailing ``.json`` is accepted).

    Raises:
        ValueError: no scenario of that name; the message lists the names.
    """
    stem = name[: -len(".json")] if isinstance(name, str) and name.endswith(".json") else name
    names = list_scenarios()
    if stem not in names:
        raise ValueError(f"unknown scenario {name!r}; scenarios are {', '.join(names)}")
    return SCENARIO_DIR / f"{stem}.json"
