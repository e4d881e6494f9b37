"""First-order Nomoto ship dynamics, discretised exactly (paper §4.1, Eq. 2-3; SPEC §3).

The model ``T·ṙ + r = K·δ`` (δ rudder in degrees, r rate of turn in deg/s) is integrated with a zero-order
hold on the rudder: over a step of length Δt the rate of turn relaxes exponentially towards ``K·δ`` and the
heading advances by the integral of the rate. Explicit Euler would be unstable here (Δt = 1 s > T = 0.35 s).

The scalar kernels :func:`apply_action`, :func:`nomoto` and :func:`advance` are the one implementation;
:func:`move_ships` runs them over the ``(E, N)`` ships of a world in one call, and :func:`apply_actions`,
:func:`nomoto_step` and :func:`advance_position` are their array forms, broadcasting over any batch shape.
"""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import DynamicsConfig
from marine_pz.core.jit import DEG, broadcast, kernel, mod360

__all__ = [
    "ACTION_NAMES",
    "advance",
    "advance_position",
    "advance_with_trig",
    "apply_action",
    "apply_actions",
    "dynamics_constants",
    "move_ships",
    "nomoto",
    "nomoto_step",
    "wrap_movers",
]

ACTION_NAMES = ("keep", "accelerate", "decelerate", "port", "starboard")
"""The ``Discrete(5)`` actions, in order (SPEC §3)."""

# dynamics_constants(), by index.
_SPEED_STEP, _SPEED_MIN, _SPEED_MAX, _RUDDER_STEP, _RUDDER_MAX, _GAIN, _TIME_CONSTANT, _DECAY, _DT = range(9)


def dynamics_constants(cfg: DynamicsConfig) -> np.ndarray:
    """The float64 numbers the kernels take: speed step and bounds, rudder step and bound, Nomoto K and T,
    ``exp(-Δt/T)`` and Δt."""
    decay = math.exp(-cfg.dt / cfg.nomoto_time_constant)
    return np.array([cfg.speed_step, cfg.speed_min, cfg.speed_max, cfg.rudder_step, cfg.rudder_max, cfg.nomoto_gain,
                     cfg.nomoto_time_constant, decay, cfg.dt])  # fmt: skip


@kernel
def apply_action(speed, rudder, action, p):
    """One discrete action applied to a speed (m/s) and a rudder angle (deg), clipped to their bounds:
    accelerate (1) and decelerate (2) change the speed by a speed step, port (3) and starboard (4) the rudder
    by a rudder step, keep (0) changes nothing."""
    speed_sign = 1.0 if action == 1 else (-1.0 if action == 2 else 0.0)
    rudder_sign = -1.0 if action == 3 else (1.0 if action == 4 else 0.0)
    speed = min(max(speed + p[_SPEED_STEP] * speed_sign, p[_SPEED_MIN]), p[_SPEED_MAX])
    rudder = min(max(rudder + p[_RUDDER_STEP] * rudder_sign, -p[_RUDDER_MAX]), p[_RUDDER_MAX])
    return speed, rudder


@kernel
def nomoto(heading, rate, rudder, p):
    """Heading (deg) and rate of turn (deg/s) after one step with the rudder held (ZOH).

    ``r(t) = K·δ + (r₀ - K·δ)·exp(-t/T)``, so after Δt the rate is ``r₁ = K·δ + (r₀ - K·δ)·e``
    with ``e = exp(-Δt/T)`` and the heading has turned by ``K·δ·Δt + (r₀ - K·δ)·T·(1 - e)``. The heading is
    wrapped to [0, 360] (``np.mod`` of a negative angle smaller than the rounding of 360 gives exactly 360.0,
    the same direction as 0).
    """
    decay = p[_DECAY]
    steady = p[_GAIN] * rudder
    transient = rate - steady
    turned = steady * p[_DT] + transient * p[_TIME_CONSTANT] * (1.0 - decay)
    return mod360(heading + turned), steady + transient * decay


@kernel
def advance(x, y, heading, speed, dt):
    """A ship moved along its (new) heading: paper Eq. 3 in the nautical convention, ``x += s·Δt·sin(ψ)``,
    ``y += s·Δt·cos(ψ)`` (x east, y north, ψ clockwise from north)."""
    x, y, _, _ = advance_with_trig(x, y, heading, speed, dt)
    return x, y


@kernel
def advance_with_trig(x, y, heading, speed, dt):
    """:func:`advance`, with the sine and cosine of the heading it used: ``(x, y, sin ψ, cos ψ)``."""
    psi = heading * DEG
    sin_h, cos_h = math.sin(psi), math.cos(psi)
    run = speed * dt
    return x + run * sin_h, y + run * cos_h, sin_h, cos_h


@kernel
def move_ships(x, y, heading, speed, rudder, rate, alive, actions, steps, rudder_draw, new_rudder, change_prob,
               random_mover, policy_cols, mover_actions, p, size, trig):  # fmt: skip
    """One step of the ``(E, N)`` moving ships of a world, in place (the agents first, A = ``alive.shape[1]``).

    Live agents apply their actions (a finished agent keeps its speed, rudder, heading and position) and count
    the step; a random mover takes the rudder ``new_rudder`` where its draw ``rudder_draw`` is below
    ``change_prob``; the policy movers (moving-ship indices ``policy_cols``) apply ``mover_actions``; every
    moving ship then turns and moves (:func:`nomoto`, :func:`advance`), and ``trig`` ((E, N, 3)) keeps each
    moved ship's new heading with its sine and cosine, which the observation reuses.

    Returns:
        ``(n_x, n_y)``: the movers that left the ``size`` × ``size`` arena across a west or east edge, and those
        that left it across a north or south edge only (:func:`wrap_movers` takes that many random draws each).
    """
    E, N = x.shape
    A = alive.shape[1]
    n_x = n_y = 0
    for e in range(E):
        for i in range(A):
            if alive[e, i]:
                steps[e, i] += 1
                speed[e, i], rudder[e, i] = apply_action(speed[e, i], rudder[e, i], actions[e, i], p)
        for m in range(N - A):
            if random_mover[m] and rudder_draw[e, m] < change_prob:
                rudder[e, A + m] = new_rudder[e, m]
        for k in range(policy_cols.size):
            j = policy_cols[k]
            speed[e, j], rudder[e, j] = apply_action(speed[e, j], rudder[e, j], mover_actions[e, k], p)
        for j in range(N):
            if j >= A or alive[e, j]:
                heading[e, j], rate[e, j] = nomoto(heading[e, j], rate[e, j], rudder[e, j], p)
    for e in range(E):  # a loop of its own: the trigonometry of many ships in flight at once
        for j in range(N):
            if j < A and not alive[e, j]:
                continue
            x[e, j], y[e, j], sin_h, cos_h = advance_with_trig(x[e, j], y[e, j], heading[e, j], speed[e, j], p[_DT])
            trig[e, j, 0], trig[e, j, 1], trig[e, j, 2] = heading[e, j], sin_h, cos_h
            if j >= A:
                if x[e, j] < 0.0 or x[e, j] > size:
                    n_x += 1
                elif y[e, j] < 0.0 or y[e, j] > size:
                    n_y += 1
    return n_x, n_y


@kernel
def wrap_movers(x, y, n_agents, size, draws_x, draws_y):
    """Movers that left the arena reappear on the opposite edge (paper §4.1), in place: a mover beyond the west
    (east) edge moves to the east (west) edge at the next of ``draws_x`` as its y; then one beyond the south
    (north) edge moves to the north (south) edge at the next of ``draws_y`` as its x (movers in row-major
    order; the draws uniform in [0, size), as many as :func:`move_ships` counted)."""
    _wrap_axis(x, y, n_agents, size, draws_x)
    _wrap_axis(y, x, n_agents, size, draws_y)


@kernel
def _wrap_axis(coord, other, n_agents, size, draws):
    """One pass of :func:`wrap_movers`: a mover beyond an edge of ``coord`` moves to the opposite edge, at the next
    of ``draws`` along ``other``."""
    E, N = coord.shape
    k = 0
    for e in range(E):
        for j in range(n_agents, N):
            if coord[e, j] < 0.0 or coord[e, j] > size:
                coord[e, j] = size if coord[e, j] < 0.0 else 0.0
                other[e, j] = draws[k]
                k += 1


def apply_actions(
    speed: np.ndarray, rudder: np.ndarray, actions: np.ndarray, cfg: DynamicsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`apply_action` over arrays: discrete actions applied to speeds (m/s) and rudders (deg).

    Args:
        speed: current speeds (m/s), any shape.
        rudder: current rudder angles (deg), broadcasting with it.
        actions: integer actions in [0, 5), broadcasting with them.
        cfg: the dynamics config (steps and bounds).

    Returns:
        The new ``(speed, rudder)``, float64 arrays of the broadcast shape.
    """
    speed, rudder, actions = broadcast(np.asarray(speed, dtype=np.float64), np.asarray(rudder, dtype=np.float64),
                                       np.asarray(actions, dtype=np.int64))  # fmt: skip
    out = np.empty((2, speed.size))
    _apply_actions(speed.reshape(-1), rudder.reshape(-1), actions.reshape(-1), dynamics_constants(cfg), out)
    return out[0].reshape(speed.shape), out[1].reshape(speed.shape)


def nomoto_step(
    heading: np.ndarray, rate: np.ndarray, rudder: np.ndarray, cfg: DynamicsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`nomoto` over arrays: the new ``(heading, rate)`` (deg, deg/s) of broadcast headings, rates and
    rudders held over one step."""
    heading, rate, rudder = broadcast(*(np.asarray(a, dtype=np.float64) for a in (heading, rate, rudder)))
    out = np.empty((2, heading.size))
    _nomoto_steps(heading.reshape(-1), rate.reshape(-1), rudder.reshape(-1), dynamics_constants(cfg), out)
    return out[0].reshape(heading.shape), out[1].reshape(heading.shape)


def advance_position(
    x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`advance` over arrays: the new ``(x, y)`` (m) of ships moving ``speed·dt`` along ``heading``."""
    x, y, heading, speed = broadcast(*(np.asarray(a, dtype=np.float64) for a in (x, y, heading, speed)))
    out = np.empty((2, x.size))
    _advances(x.reshape(-1), y.reshape(-1), heading.reshape(-1), speed.reshape(-1), float(dt), out)
    return out[0].reshape(x.shape), out[1].reshape(x.shape)


@kernel
def _apply_actions(speed, rudder, actions, p, out):
    for k in range(speed.size):
        out[0, k], out[1, k] = apply_action(speed[k], rudder[k], actions[k], p)


@kernel
def _nomoto_steps(heading, rate, rudder, p, out):
    for k in range(heading.size):
        out[0, k], out[1, k] = nomoto(heading[k], rate[k], rudder[k], p)


@kernel
def _advances(x, y, heading, speed, dt, out):
    for k in range(x.size):
        out[0, k], out[1, k] = advance(x[k], y[k], heading[k], speed[k], dt)
