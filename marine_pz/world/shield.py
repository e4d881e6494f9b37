"""The Rules' shield in the batched world (SPEC §11): for every shielded ship of every environment, the actions
that keep its duties (:mod:`marine_pz.rules.duties`), the emergency rule, and the shield's own choice of action.

**Prediction.** An action's prediction is the heading sequence of this action followed by the helm centred, one
rudder step per step until zero (SPEC §3's exact Nomoto step, :func:`marine_pz.core.dynamics.nomoto`), at the
speed after the action, and the positions along it. Its i-th step is world step t + 1 + i.

**Admissible actions.** A hold admits an action when every predicted heading at a step ≥ k_s = k0 +
``check_delay`` lies within ψ_ref ± (``course_tolerance`` − ``shield_course_margin``) and the speed after it
within s_ref ± (``speed_tolerance`` − ``shield_speed_margin``); no-port admits it when no predicted heading at a
step ≥ k_s lies below ψ_ref − (``max_port_turn`` − ``shield_course_margin``). The last predicted heading, where
the helm has settled, stands for every later step. With ``shield_give_way``, a give-way or overtaking duty
admits an action whose predicted positions do not cross the other ship's course line ahead of it (the other at
constant velocity). A ship's mask is the intersection over its duties; where that is empty, the actions of least
predicted excess (degrees past the bounds, a speed excess counted at ``course_tolerance / speed_tolerance``
degrees per m/s). A mask is never empty.

**Emergency (Rules 2(b), 17(b)).** Where the duties restrict the mask and every admitted action, continued as
predicted, would within ``shield_emergency_horizon`` steps leave the arena, come within the hitbox of a static
obstacle, or within the hitbox of a ship (the others at constant velocity), the mask lifts to the actions that
avoid it (all five if none does), and the step is an emergency.

**The shield's action** (``enforce``): among the admitted actions, the one whose prediction stays nearest ψ_ref
and s_ref over the ship's holds (the first in action order on a tie; ``keep`` where nothing holds).
"""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.dynamics import advance, apply_action, nomoto
from marine_pz.core.jit import DEG, kernel
from marine_pz.core.jit import wrap180 as wrap180_scalar
from marine_pz.rules.duties import GIVE_WAY_DUTY, HOLD, NO_PORT, current_duties, duty_names
from marine_pz.rules.encounters import COURSE_TOL, DELAY, MAX_PORT, SPEED_TOL

__all__ = ["Shielding", "shield_constants", "shield_masks"]

N_ACTIONS = 5
_COURSE_HORIZON = 8
"""Prediction steps that cover a full rudder centred (20° at 5° a step) and the rate's decay after it."""
_RUDDER_STEP, _DT = 3, 8  # marine_pz.core.dynamics.dynamics_constants() indices
_TOL = 1e-9  # (deg) an excess below this is none: float rounding of a heading kept exactly
_NAMES_OF_BITS = [duty_names(bits) for bits in range(8)]


def shield_constants(config) -> np.ndarray:
    """The float64 numbers of :func:`shield_masks`: the course and speed margins, the emergency horizon (steps),
    the prediction length, half the arena, the hitbox radius squared and the give-way mask flag."""
    sh, w = config.shield, config.world
    steps = max(_COURSE_HORIZON, sh.shield_emergency_horizon)
    return np.array([sh.shield_course_margin, sh.shield_speed_margin, sh.shield_emergency_horizon, steps,
                     0.5 * w.arena_size, w.hitbox_radius**2, float(sh.shield_give_way)])  # fmt: skip


class Shielding:
    """The shield's part of :class:`marine_pz.world.World` (a part of its class, on its arrays): the masks of the
    agents and the policy movers after every step and reset, and the actions of a step checked against them.

    Attributes:
        shield: the mode, ``"off"``, ``"mask"`` or ``"enforce"`` (``EnvConfig.shield``).
    """

    def _init_shield(self) -> None:
        E, A, N = self.n_envs, self.n_agents, self.n_agents + self.n_movers
        self.shield = self.config.shield.shield
        if self.shield == "off":
            return
        cols = np.concatenate([np.arange(A), self._policy_cols]).astype(np.intp)  # the shielded moving ships
        self._shield_cols = cols
        # Each shielded ship's row among the judge's own ships: the agents, or every moving ship (policy movers).
        self._shield_own = cols if self.judge.shape[1] == N else np.arange(A, dtype=np.intp)
        self._mask = np.ones((E, cols.size, N_ACTIONS), dtype=bool)
        self._emergency = np.zeros((E, cols.size), dtype=bool)
        self._best = np.zeros((E, cols.size), dtype=np.int64)
        self._shield_p = shield_constants(self.config)
        self._moving_now = np.ones((E, N), dtype=bool)  # the moving ships in the world: [:, :A] = alive
        self.duties = self.executed_duties = current_duties(self.judge)  # none before the first reset

    @property
    def action_mask(self) -> np.ndarray | None:
        """``(E, A, 5)`` bool, the actions admitted for each agent's next action (None without a shield)."""
        return None if self.shield == "off" else self._mask[:, : self.n_agents]

    @property
    def mover_action_mask(self) -> np.ndarray | None:
        """``(E, P, 5)`` bool, the actions admitted for each policy mover's next action (None without a shield)."""
        return None if self.shield == "off" else self._mask[:, self.n_agents :]

    def _update_shield(self) -> None:
        """The duties and masks of every shielded ship after the step the judge has just taken (or a reset)."""
        if self.shield == "off":
            return
        sh, enc = self.config.shield, self.judge.encounters
        d = self.duties = current_duties(self.judge, sh.shield_release, sh.shield_hold_end)
        self._moving_now[:, : self.n_agents] = self.alive
        shield_masks(self.judge.t, self.x, self.y, self.heading, self.speed, self.rudder, self.rate, self._moving_now,
                     self._shield_cols, self._shield_own, self.static_x, self.static_y, self._dynamics, enc.p,
                     self._shield_p, d["kind"], d["k0"], d["psi_ref"], d["speed_ref"], self._mask, self._emergency,
                     self._best)  # fmt: skip

    def _shield_actions(self, actions: np.ndarray, mover_actions: np.ndarray) -> tuple[np.ndarray, ...]:
        """The actions of a step checked against the masks: ``(actions, mover_actions, overridden, outside_mask,
        emergency)``, the actions replaced by the shield's own where outside the mask under ``enforce``; the
        flags are ``(E, A)`` for the agents (finished agents: all False)."""
        self.executed_duties = self.duties
        shape = self.alive.shape
        actions, mover_actions = actions.copy(), mover_actions.copy()
        overridden, outside, emergency = np.empty(shape, bool), np.empty(shape, bool), np.empty(shape, bool)
        apply_masks(self._mask, self._best, self._emergency, self.alive, actions, mover_actions,
                    self.shield == "enforce", overridden, outside, emergency)  # fmt: skip
        return actions, mover_actions, overridden, outside, emergency

    def shield_duties_of_env(self, env: int, executed: bool = True) -> list[list[tuple[int, str, float, float]]]:
        """:meth:`shield_duties` of every agent of environment ``env`` at once (one list per agent)."""
        out: list[list[tuple[int, str, float, float]]] = [[] for _ in range(self.n_agents)]
        if self.shield == "off":
            return out
        d = self.executed_duties if executed else self.duties
        kind = d["kind"][env]
        if not kind.any():
            return out
        agents, others = np.nonzero(kind[self._shield_own[: self.n_agents]])
        if agents.size:
            rows = self._shield_own[agents]
            psi, speed = d["psi_ref"][env, rows, others].tolist(), d["speed_ref"][env, rows, others].tolist()
            bits = kind[rows, others].tolist()
            for a, n, b, p, v in zip(agents.tolist(), others.tolist(), bits, psi, speed, strict=True):
                out[a].extend((n, name, p, v) for name in _NAMES_OF_BITS[b])
        return out

    def shield_duties(self, env: int, agent: int, executed: bool = True) -> list[tuple[int, str, float, float]]:
        """The duties of agent ``agent`` of environment ``env`` toward each moving ship: ``(other ship index,
        duty, ψ_ref (deg), s_ref (m/s))``, one entry per duty (``hold``, ``no_port``, ``give_way``); those behind
        the mask of the action executed last (``executed``), or behind the mask of its next action."""
        return self.shield_duties_of_env(env, executed)[agent]

@kernel
def apply_masks(mask, best, emergency, alive, actions, mover_actions, enforce, overridden, outside, flagged):
    """The actions of a step against the masks, in place: under ``enforce`` an action outside its mask becomes
    the shield's ``best``; writes the agents' ``(E, A)`` ``overridden``, ``outside`` and ``flagged`` (emergency)
    flags (a finished agent: all False)."""
    E, A = actions.shape
    for e in range(E):
        for o in range(mask.shape[1]):
            if o < A:
                a = actions[e, o]
                out = alive[e, o] and not mask[e, o, a]
                outside[e, o], flagged[e, o] = out, alive[e, o] and emergency[e, o]
                overridden[e, o] = out and enforce
                if out and enforce:
                    actions[e, o] = best[e, o]
            else:
                a = mover_actions[e, o - A]
                if enforce and not mask[e, o, a]:
                    mover_actions[e, o - A] = best[e, o]


@kernel
def shield_masks(t, x, y, heading, speed, rudder, rate, moving, cols, rows, static_x, static_y, dyn, jp, sp, kind,
                 duty_k0, duty_psi, duty_speed, mask, emergency, best):  # fmt: skip
    """The masks of the ships at moving-ship indices ``cols`` (shielded ship o is own ship ``rows[o]`` of the
    duties ``(E, J, N)``) after step ``t``: writes ``mask`` ((E, O, 5) bool), ``emergency`` ((E, O) bool) and
    ``best`` ((E, O) int64, the shield's action). ``moving`` (E, N): the moving ships in the world; a ship not in
    it gets every action. ``dyn``, ``jp``, ``sp``: the dynamics', the judge's and the shield's constants."""
    E, O = mask.shape[0], mask.shape[1]
    N = x.shape[1]
    S = static_x.shape[1]
    P = int(sp[3])
    H = int(sp[2])
    half, hit2, give_way_mask = sp[4], sp[5], sp[6] > 0
    course_bound = jp[COURSE_TOL] - sp[0]
    port_bound = jp[MAX_PORT] - sp[0]
    speed_bound = jp[SPEED_TOL] - sp[1]
    speed_weight = jp[COURSE_TOL] / jp[SPEED_TOL]
    ph = np.empty((N_ACTIONS, P))
    px = np.empty((N_ACTIONS, P))
    py = np.empty((N_ACTIONS, P))
    ps = np.empty(N_ACTIONS)
    excess = np.empty(N_ACTIONS)
    cost = np.empty(N_ACTIONS)
    ok = np.empty(N_ACTIONS, np.bool_)
    danger = np.empty(N_ACTIONS, np.bool_)
    for e in range(E):
        for o in range(O):
            c, j = cols[o], rows[o]
            emergency[e, o], best[e, o] = False, 0
            if not moving[e, c]:
                for a in range(N_ACTIONS):
                    mask[e, o, a] = True
                continue
            for a in range(N_ACTIONS):
                ps[a] = _predict(x[e, c], y[e, c], heading[e, c], speed[e, c], rudder[e, c], rate[e, c], a, dyn, P,
                                 ph[a], px[a], py[a])  # fmt: skip
                excess[a], cost[a] = 0.0, 0.0
            restricted = False
            for n in range(N):
                bits = kind[e, j, n]
                if bits == 0:
                    continue
                psi, s_ref = duty_psi[e, j, n], duty_speed[e, j, n]
                first = duty_k0[e, j, n] + int(jp[DELAY]) - (t + 1)  # the first checked prediction step
                for a in range(N_ACTIONS):
                    if bits & HOLD:
                        worst, farthest = 0.0, 0.0
                        for i in range(P):
                            turn = abs(wrap180_scalar(ph[a, i] - psi))
                            farthest = max(farthest, turn)
                            if i >= first or i == P - 1:
                                worst = max(worst, turn)
                        cost[a] += farthest + speed_weight * abs(ps[a] - s_ref)
                        excess[a] += max(0.0, worst - course_bound)
                        excess[a] += speed_weight * max(0.0, abs(ps[a] - s_ref) - speed_bound)
                    if bits & NO_PORT:
                        lowest = 0.0
                        for i in range(P):
                            if i >= first or i == P - 1:
                                lowest = min(lowest, wrap180_scalar(ph[a, i] - psi))
                        excess[a] += max(0.0, -port_bound - lowest)
                    if give_way_mask and bits & GIVE_WAY_DUTY:
                        excess[a] += _crossings_ahead(px[a], py[a], x[e, n], y[e, n], heading[e, n], speed[e, n], H)
            lowest_excess = np.inf
            for a in range(N_ACTIONS):
                lowest_excess = min(lowest_excess, excess[a])
            for a in range(N_ACTIONS):
                ok[a] = excess[a] <= lowest_excess + _TOL
                restricted |= not ok[a]
            if restricted and H > 0:
                safe_admitted, any_safe = False, False
                for a in range(N_ACTIONS):
                    danger[a] = _in_danger(px[a], py[a], e, c, x, y, heading, speed, moving, static_x, static_y, S,
                                           half, hit2, H)  # fmt: skip
                    safe_admitted |= ok[a] and not danger[a]
                    any_safe |= not danger[a]
                if not safe_admitted:
                    emergency[e, o] = True
                    for a in range(N_ACTIONS):
                        ok[a] = not danger[a] or not any_safe
            choice, lowest_cost = -1, np.inf
            for a in range(N_ACTIONS):
                mask[e, o, a] = ok[a]
                if ok[a] and cost[a] < lowest_cost - _TOL:
                    choice, lowest_cost = a, cost[a]
            best[e, o] = choice


@kernel
def _predict(x, y, heading, speed, rudder, rate, action, dyn, P, out_h, out_x, out_y):
    """The prediction of ``action`` from a ship's state: ``P`` headings and positions written, the speed after it
    returned."""
    s, d = apply_action(speed, rudder, action, dyn)
    h, r = heading, rate
    step = dyn[_RUDDER_STEP]
    for i in range(P):
        if i > 0:  # the helm centred one rudder step per step
            d = max(d - step, 0.0) if d > 0 else min(d + step, 0.0)
        h, r = nomoto(h, r, d, dyn)
        x, y = advance(x, y, h, s, dyn[_DT])
        out_h[i], out_x[i], out_y[i] = h, x, y
    return s


@kernel
def _in_danger(px, py, e, c, x, y, heading, speed, moving, static_x, static_y, S, half, hit2, H):
    """Whether predicted positions ``px, py`` of ship ``c`` leave the arena, or come within the hitbox of a static
    obstacle or of another moving ship at constant velocity, within ``H`` steps."""
    N = x.shape[1]
    for i in range(H):
        if max(abs(px[i] - half), abs(py[i] - half)) > half:
            return True
        for k in range(S):
            if (px[i] - static_x[e, k]) ** 2 + (py[i] - static_y[e, k]) ** 2 <= hit2:
                return True
        for m in range(N):
            if m == c or not moving[e, m]:
                continue
            run = speed[e, m] * (i + 1)
            rad = heading[e, m] * DEG
            if (px[i] - x[e, m] - run * math.sin(rad)) ** 2 + (py[i] - y[e, m] - run * math.cos(rad)) ** 2 <= hit2:
                return True
    return False


@kernel
def _crossings_ahead(px, py, bx, by, b_heading, b_speed, H):
    """1.0 where predicted positions ``px, py`` cross the course line of a ship at ``bx, by`` on a constant
    velocity ahead of it within ``H`` steps (the judge's ``crossed_ahead`` test), else 0.0."""
    rad = b_heading * DEG
    ux, uy = math.sin(rad), math.cos(rad)
    previous = 0.0
    for i in range(H):
        run = b_speed * (i + 1)
        qx, qy = px[i] - (bx + run * ux), py[i] - (by + run * uy)
        cross = ux * qy - uy * qx
        if i > 0 and (previous * cross < 0 or (previous != 0 and cross == 0)) and qx * ux + qy * uy > 0:
            return 1.0
        previous = cross
    return 0.0
