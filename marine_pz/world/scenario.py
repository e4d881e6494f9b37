"""Explicit scenarios: a JSON-friendly description of one initial state, validated into arrays.

Format (world frame, metres, nautical degrees, m/s; ``rudder`` optional, default 0)::

    {"size": 350.0,
     "ships": [
       {"role": "agent", "x": 175, "y": 40, "heading": 0, "speed": 3, "goal": [175, 310]},
       {"role": "mover", "behavior": "constant", "x": 175, "y": 300, "heading": 180, "speed": 3},
       {"role": "mover", "behavior": "random", "x": 250, "y": 200, "heading": 270, "speed": 2.5, "rudder": 5},
       {"role": "mover", "behavior": "policy", "x": 40, "y": 200, "heading": 90, "speed": 3, "goal": [320, 200]},
       {"role": "static", "x": 120, "y": 160}]}

A ``policy`` mover is steered by a trained policy (``parallel_env(mover_policy=PATH)``) and needs a ``goal``;
other movers take none.

``size`` is optional (default: the config's ``arena_size``). Agents are named ``ship_0, ship_1, ...`` and
movers ``mover_0, ...`` in the order they appear. Every error is a :class:`ValueError` naming the ship's
index in ``ships`` and the field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from marine_pz.core.config import MOVER_BEHAVIORS, EnvConfig

__all__ = ["Scenario", "load_scenario"]

_KEYS = {
    "agent": ({"role", "x", "y", "heading", "speed", "goal"}, {"rudder"}),
    "mover": ({"role", "behavior", "x", "y", "heading", "speed"}, {"rudder", "goal"}),
    "static": ({"role", "x", "y"}, set()),
}


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario. Arrays per role, in the order the ships appear in the source."""

    size: float
    agent_state: np.ndarray
    """(A, 5) float64: x, y (m), heading (deg), speed (m/s), rudder (deg)."""
    agent_goal: np.ndarray
    """(A, 2) float64 goal positions (m)."""
    mover_state: np.ndarray
    """(M, 5) float64, as agent_state."""
    mover_behavior: tuple[str, ...]
    """(M,) behaviour of each mover."""
    mover_goal: np.ndarray
    """(M, 2) float64 goals of the ``policy`` movers (NaN for the others)."""
    static_xy: np.ndarray
    """(S, 2) float64 positions (m)."""
    source: dict[str, Any]
    """The scenario as given (a plain dict)."""

    @property
    def n_agents(self) -> int:
        return len(self.agent_state)

    @property
    def n_movers(self) -> int:
        return len(self.mover_state)

    @property
    def n_static(self) -> int:
        return len(self.static_xy)

    def config_fields(self) -> dict[str, Any]:
        """The flat config fields this scenario fixes (counts and arena size)."""
        return {
            "arena_size": self.size,
            "n_agents": self.n_agents,
            "n_movers": self.n_movers,
            "n_static": self.n_static,
        }


def _number(i: int, ship: Mapping[str, Any], key: str) -> float:
    value = ship[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"scenario ship {i}: field {key!r} must be a finite number, got {value!r}")
    return float(value)


def _goal(i: int, ship: Mapping[str, Any], x: float, y: float, size: float, radius: float) -> tuple[float, float]:
    goal = ship["goal"]
    if not isinstance(goal, (list, tuple)) or len(goal) != 2:
        raise ValueError(f"scenario ship {i}: field 'goal' must be [x, y], got {goal!r}")
    gx = _number(i, {"goal": goal[0]}, "goal")
    gy = _number(i, {"goal": goal[1]}, "goal")
    if not (0.0 <= gx <= size and 0.0 <= gy <= size):
        raise ValueError(f"scenario ship {i}: field 'goal' = {list(goal)} is outside the arena")
    if math.hypot(gx - x, gy - y) <= radius:
        raise ValueError(f"scenario ship {i}: field 'goal' is within the goal radius ({radius} m) of the start")
    return gx, gy


def load_scenario(source: Mapping[str, Any] | str | PathLike, config: EnvConfig | None = None) -> Scenario:
    """Validate a scenario (a dict, or a path to a JSON file) against a config.

    Args:
        source: the scenario dict, or the path of a JSON file holding one.
        config: speed, rudder, hitbox and goal bounds to check against; defaults if None.

    Raises:
        ValueError: a malformed scenario, naming the ship index and the field.
    """
    config = config if config is not None else EnvConfig()
    if isinstance(source, (str, PathLike)):
        path = Path(source)
        try:
            source = json.loads(path.read_text())
        except OSError as err:
            raise ValueError(f"cannot read scenario file {path}: {err}") from err
        except json.JSONDecodeError as err:
            raise ValueError(f"scenario file {path} is not valid JSON: {err}") from err
    if not isinstance(source, Mapping):
        raise ValueError(f"a scenario must be a mapping with 'ships', got {type(source).__name__}")
    unknown = set(source) - {"size", "ships"}
    if unknown:
        raise ValueError(f"scenario: unknown top-level key(s) {sorted(unknown)}; expected 'size' and 'ships'")
    size = source.get("size", config.world.arena_size)
    if isinstance(size, bool) or not isinstance(size, (int, float)) or not math.isfinite(size) or size <= 0:
        raise ValueError(f"scenario: field 'size' must be a positive number, got {size!r}")
    ships = source.get("ships")
    if not isinstance(ships, list) or not ships:
        raise ValueError("scenario: field 'ships' must be a non-empty list")

    dyn, world = config.dynamics, config.world
    agents, goals, movers, behaviors, mover_goals, statics = [], [], [], [], [], []
    for i, ship in enumerate(ships):
        if not isinstance(ship, Mapping):
            raise ValueError(f"scenario ship {i}: must be a mapping, got {type(ship).__name__}")
        role = ship.get("role")
        if not isinstance(role, str) or role not in _KEYS:
            raise ValueError(f"scenario ship {i}: field 'role' must be one of {sorted(_KEYS)}, got {role!r}")
        required, optional = _KEYS[role]
        missing = sorted(required - set(ship))
        if missing:
            raise ValueError(f"scenario ship {i} ({role}): missing field {missing[0]!r}")
        extra = sorted(set(ship) - required - optional)
        if extra:
            raise ValueError(f"scenario ship {i} ({role}): unknown key {extra[0]!r}")
        x, y = _number(i, ship, "x"), _number(i, ship, "y")
        for key, value in (("x", x), ("y", y)):
            if not 0.0 <= value <= size:
                raise ValueError(f"scenario ship {i}: field {key!r} = {value} is outside the arena [0, {size}]")
        if role == "static":
            statics.append((x, y))
            continue
        heading = _number(i, ship, "heading") % 360.0
        speed = _number(i, ship, "speed")
        rudder = _number(i, ship, "rudder") if "rudder" in ship else 0.0
        if abs(rudder) > dyn.rudder_max:
            raise ValueError(
                f"scenario ship {i}: field 'rudder' = {rudder} is outside [-{dyn.rudder_max}, {dyn.rudder_max}]"
            )
        state = (x, y, heading, speed, rudder)
        if role == "agent":
            if not dyn.speed_min <= speed <= dyn.speed_max:
                raise ValueError(
                    f"scenario ship {i}: field 'speed' = {speed} is outside [{dyn.speed_min}, {dyn.speed_max}]"
                )
            agents.append(state)
            goals.append(_goal(i, ship, x, y, size, world.goal_radius))
        else:
            if speed < 0:
                raise ValueError(f"scenario ship {i}: field 'speed' must be non-negative, got {speed}")
            if not isinstance(ship["behavior"], str) or ship["behavior"] not in MOVER_BEHAVIORS:
                raise ValueError(
                    f"scenario ship {i}: field 'behavior' must be one of {MOVER_BEHAVIORS}, got {ship['behavior']!r}"
                )
            if (ship["behavior"] == "policy") != ("goal" in ship):
                raise ValueError(
                    f"scenario ship {i}: a mover needs field 'goal' exactly when its behavior is 'policy'"
                    f" (behavior {ship['behavior']!r}, goal {'given' if 'goal' in ship else 'missing'})"
                )
            movers.append(state)
            behaviors.append(ship["behavior"])
            has_goal = "goal" in ship
            mover_goals.append(_goal(i, ship, x, y, size, world.goal_radius) if has_goal else (math.nan, math.nan))
    if not agents:
        raise ValueError("scenario: field 'ships' must contain at least one ship with role 'agent'")

    xy = np.array([[float(s["x"]), float(s["y"])] for s in ships])
    dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(dist, np.inf)
    close = np.argwhere(dist <= world.hitbox_radius)
    if len(close):
        i, j = sorted(close[0])
        raise ValueError(
            f"scenario ship {j}: fields 'x', 'y' start inside the hitbox ({world.hitbox_radius} m) of ship {i}"
        )
    return Scenario(
        size=float(size),
        agent_state=np.array(agents, dtype=np.float64).reshape(-1, 5),
        agent_goal=np.array(goals, dtype=np.float64).reshape(-1, 2),
        mover_state=np.array(movers, dtype=np.float64).reshape(-1, 5),
        mover_behavior=tuple(behaviors),
        mover_goal=np.array(mover_goals, dtype=np.float64).reshape(-1, 2),
        static_xy=np.array(statics, dtype=np.float64).reshape(-1, 2),
        source=json.loads(json.dumps(dict(source))),
    )
