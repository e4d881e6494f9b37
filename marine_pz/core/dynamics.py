"""First-order Nomoto ship dynamics, discretised exactly (paper §4.1, Eq. 2-3; SPEC §3).

The model ``T·ṙ + r = K·δ`` (δ rudder in degrees, r rate of turn in deg/s) is integrated with a zero-order
hold on the rudder: over a step of length Δt the rate of turn relaxes exponentially towards ``K·δ`` and the
heading advances by the integral of the rate. Explicit Euler would be unstable here (Δt = 1 s > T = 0.35 s).
All functions broadcast over any batch shape, e.g. ``(E, N)`` environments × ships.
"""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import DynamicsConfig

__all__ = ["ACTION_NAMES", "advance_position", "apply_actions", "nomoto_step"]

ACTION_NAMES = ("keep", "accelerate", "decelerate", "port", "starboard")
"""The ``Discrete(5)`` actions, in order (SPEC §3)."""

# Per action: (speed change in units of speed_step, rudder change in units of rudder_step).
_SPEED_SIGN = np.array([0.0, 1.0, -1.0, 0.0, 0.0])
_RUDDER_SIGN = np.array([0.0, 0.0, 0.0, -1.0, 1.0])


def apply_actions(
    speed: np.ndarray, rudder: np.ndarray, actions: np.ndarray, cfg: DynamicsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Apply discrete actions to speed (m/s) and rudder (deg), clipped to their bounds.

    Args:
        speed: current speeds (m/s), any shape.
        rudder: current rudder angles (deg), same shape.
        actions: integer actions in [0, 5), same shape.
        cfg: the dynamics config (steps and bounds).

    Returns:
        The new ``(speed, rudder)``.
    """
    speed = np.minimum(np.maximum(speed + cfg.speed_step * _SPEED_SIGN[actions], cfg.speed_min), cfg.speed_max)
    rudder = np.minimum(np.maximum(rudder + cfg.rudder_step * _RUDDER_SIGN[actions], -cfg.rudder_max), cfg.rudder_max)
    return speed, rudder


def nomoto_step(
    heading: np.ndarray, rate: np.ndarray, rudder: np.ndarray, cfg: DynamicsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Advance heading (deg) and rate of turn (deg/s) over one step with the rudder held (ZOH).

    ``r(t) = K·δ + (r₀ - K·δ)·exp(-t/T)``, so after Δt the rate is ``r₁ = K·δ + (r₀ - K·δ)·e``
    with ``e = exp(-Δt/T)`` and the heading has turned by ``K·δ·Δt + (r₀ - K·δ)·T·(1 - e)``.

    Returns:
        The new ``(heading, rate)``; heading wrapped to [0, 360] (``np.mod`` of a negative angle smaller than
        the rounding of 360 gives exactly 360.0, the same direction as 0).
    """
    decay = math.exp(-cfg.dt / cfg.nomoto_time_constant)
    steady = cfg.nomoto_gain * rudder
    transient = rate - steady
    turned = steady * cfg.dt + transient * cfg.nomoto_time_constant * (1.0 - decay)
    return np.mod(heading + turned, 360.0), steady + transient * decay


def advance_position(
    x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Move ships along their (new) heading: paper Eq. 3 in the nautical convention.

    ``x += s·Δt·sin(ψ)``, ``y += s·Δt·cos(ψ)`` (x east, y north, ψ clockwise from north).
    """
    psi = np.deg2rad(heading)
    run = speed * dt
    return x + run * np.sin(psi), y + run * np.cos(psi)
