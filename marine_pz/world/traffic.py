"""Traffic steered by a policy: the protocol through which a world's ``policy`` movers get their actions.

A :class:`~marine_pz.world.World` built with ``traffic=`` calls it: :meth:`Traffic.reset` when every
environment starts anew, and :meth:`Traffic.__call__` at every step for the ``(E, P)`` actions of its P policy
movers, which the traffic computes from their grids (``world.observe_movers()``). The world never imports
what implements it; :class:`marine_pz.rl.PolicyMovers` (a trained policy with a frame stack per mover) does,
and :func:`load_traffic` finds it for a checkpoint's path through the ``marine_pz.traffic`` entry point that
the package declares, so that ``marine_pz.parallel_env(mover_policy=PATH)`` works while the environment layer
stays free of the learning layer (and of torch).
"""

from __future__ import annotations

from importlib.metadata import entry_points
from os import PathLike
from typing import Any, Protocol, runtime_checkable

import numpy as np

from marine_pz.core.config import EnvConfig

__all__ = ["TRAFFIC_ENTRY_POINTS", "Traffic", "TrafficWorld", "load_traffic"]

TRAFFIC_ENTRY_POINTS = "marine_pz.traffic"
"""The entry-point group of the traffic loaders; its ``checkpoint`` entry loads a checkpoint's path."""


class TrafficWorld(Protocol):
    """What a traffic sees of the world that calls it (:class:`marine_pz.world.World` is one): the protocol keeps
    this module free of the world's own, so that neither imports the other."""

    n_envs: int
    """E, the environments."""
    n_policy_movers: int
    """P, the ``policy`` movers of each environment."""
    episode: np.ndarray
    """``(E,)`` int64 resets of each environment so far (a change: that environment started anew)."""
    mover_config: EnvConfig
    """The config whose grid the movers see."""
    rng: np.random.Generator
    """The world's one random generator."""
    shield: str
    """The shield's mode (``EnvConfig.shield``): ``"off"``, ``"mask"`` or ``"enforce"``."""
    mover_action_mask: np.ndarray | None
    """``(E, P, 5)`` bool, the actions the shield admits for each policy mover's next action (None: no shield)."""

    def observe_movers(self) -> np.ndarray:
        """``(E, P, C)`` float32 collision grids of the policy movers."""
        ...


@runtime_checkable
class Traffic(Protocol):
    """What drives the ``policy`` movers of a world."""

    def view(self, config: EnvConfig) -> EnvConfig:
        """The config whose grid and COLREG sections the movers see in a world of ``config`` (a policy trained on
        another grid sees that one): the world's ``mover_config``."""
        ...

    def reset(self, world: TrafficWorld) -> None:
        """Every environment of ``world`` has started anew: fresh state for every mover."""
        ...

    def __call__(self, world: TrafficWorld) -> np.ndarray:
        """The ``(E, P)`` integer actions of the world's P policy movers for the coming step."""
        ...


def load_traffic(source: str | PathLike | Any) -> Traffic:
    """``source`` itself if it is a :class:`Traffic`, else the traffic that the ``checkpoint`` loader of the
    ``marine_pz.traffic`` entry points builds from it: :class:`marine_pz.rl.PolicyMovers` of a checkpoint's path
    or of a loaded ``marine_pz.rl.Policy``.

    Raises:
        RuntimeError: no loader is installed (the package is not installed).
    """
    if isinstance(source, Traffic):
        return source
    loaders = [e for e in entry_points(group=TRAFFIC_ENTRY_POINTS) if e.name == "checkpoint"]
    if not loaders:
        raise RuntimeError(
            f"no {TRAFFIC_ENTRY_POINTS!r} entry point 'checkpoint' is installed to load {str(source)!r}: install "
            'marine_pz (pip install -e ".[train]") or pass a Traffic such as marine_pz.rl.PolicyMovers(path)'
        )
    return loaders[0].load()(source)
