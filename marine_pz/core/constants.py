"""Constants every layer names, kept free of gymnasium so that ``import marine_pz`` stays numpy and numba only."""

from __future__ import annotations

__all__ = ["SINGLE_SHIP_ID"]

SINGLE_SHIP_ID = "marine_pz/SingleShip-v0"
"""``gymnasium.make(SINGLE_SHIP_ID, **config_fields)``: the single learner (:class:`marine_pz.envs.SingleShipEnv`)."""
