"""Observing (SPEC §5-6): every agent's and every policy mover's collision grid with the COLREG class of each of
its pairs, built in one kernel per call over the world's arrays. :class:`Observing` is the part of
:class:`marine_pz.world.World` that draws the grids."""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import EnvConfig
from marine_pz.core.jit import DEG, kernel
from marine_pz.perception import colregs
from marine_pz.perception.grid import GridLayout, grid_kernel, tally
from marine_pz.perception.rules_reading import judge_constants, rules_class

__all__ = ["Observing"]


class Observing:
    """The observing methods of :class:`marine_pz.world.World` (a part of its class, on its arrays)."""

    def observe(self) -> np.ndarray:
        """The collision grid of every agent, and the COLREG class of every pair (kept in ``pair_classes``).

        An agent whose episode ended in the last step gets the grid of its final state (the observation that
        goes with its last reward, which a learner bootstrapping a truncated episode needs): it sees the ships
        at sea and the other agents that ended in the same step, where they stopped. The ships at sea no longer
        see it, and the COLREG classes (``classes``, ``in_horizon``) are those between ships at sea only;
        agents that finished earlier get all-zero grids.

        Returns:
            ``(E, A, C)`` float32 grids.
        """
        E, A = self.alive.shape
        active = self.alive | self.just_ended
        self._moving[:, :A] = self.alive
        grids = np.empty((E, A, self.layout.n_cells), np.float32)
        self.pair_classes = np.empty(self.pair_classes.shape, np.int8)
        self.pair_in_horizon = np.empty(self.pair_in_horizon.shape, bool)
        _observe(self.x, self.y, self.heading, self.speed, self._trig, self._agent_cols, self.pair_others,
                 self.goal_x, self.goal_y, self.static_x, self.static_y, self._moving, active, self.just_ended,
                 self.alive, self.config.grid.horizon**2, *self._views[None], grids, self.pair_classes,
                 self.pair_in_horizon)  # fmt: skip
        return grids

    @property
    def classes(self) -> np.ndarray:
        """``(E, A, N)`` int8 COLREG code of each (agent, moving ship) pair at the last :meth:`observe`
        (``NONE`` for the agent itself and for ships it does not see); a new array."""
        return self._spread(self.pair_classes)

    @property
    def in_horizon(self) -> np.ndarray:
        """``(E, A, N)`` bool, each agent sees that moving ship within its horizon (last :meth:`observe`)."""
        return self._spread(self.pair_in_horizon)

    def _spread(self, pairs: np.ndarray) -> np.ndarray:
        """An ``(E, A, N - 1)`` array in ``pair_others`` pair order as ``(E, A, N)``, zero on each agent itself."""
        out = np.zeros((self.n_envs, self.n_agents, self.n_agents + self.n_movers), dtype=pairs.dtype)
        out[:, self._rows, self.pair_others] = pairs
        return out

    def observe_movers(self) -> np.ndarray:
        """The collision grid of every ``policy`` mover, as an agent would see it (goal, walls, obstacles,
        every other moving ship in the world with its predictions and COLREG class).

        Returns:
            ``(E, P)`` float32 grids, P the number of policy movers (mover order).
        """
        E, P = self.n_envs, self.n_policy_movers
        active = np.ones((E, P), dtype=bool)  # a mover never leaves the world
        self._moving[:, : self.n_agents] = self.alive
        grids = np.empty((E, P, self.mover_layout.n_cells), np.float32)
        codes = np.empty((E, P, self._mover_others.shape[1]), np.int8)
        view = self._views["movers" if "movers" in self._views else None]
        _observe(self.x, self.y, self.heading, self.speed, self._trig, self._policy_cols, self._mover_others,
                 self.mover_goal_x, self.mover_goal_y, self.static_x, self.static_y, self._moving, active, ~active,
                 active, 0.0, *view, grids, codes, codes.astype(bool))  # fmt: skip
        return grids

    @staticmethod
    def _view_arrays(config: EnvConfig, layout: GridLayout, S: int, N: int) -> tuple:
        """What :func:`_observe` needs of the config a set of observers sees in a world of S static obstacles
        and N moving ships: the COLREG reading (1: rules), the thresholds of its classes, the tally of its sums
        (:func:`marine_pz.perception.grid.tally`) and its grid layout."""
        c, g = config.colreg, config.grid
        thresholds = colregs.thresholds(c, g.horizon) if c.colreg_reading == "paper" else judge_constants(config.judge)
        return (int(c.colreg_reading == "rules"), thresholds, tally(S, N - 1, g.n_predictions), *layout.arrays)


@kernel
def _observe(x, y, heading, speed, trig, cols, others, goal_x, goal_y, static_x, static_y, moving, active, final, keep,
             horizon2, rules, thresholds, T, p, lookup, centers, basis, weights, grids, codes,
             in_horizon):  # fmt: skip
    """The grids of the observers at moving-ship indices ``cols`` and the COLREG classes of their pairs.

    Observer o sees the moving ships ``others[o]`` (every moving ship but itself) that are ``moving`` (in the
    world), if it is ``active``; an observer ending this step (``final``, observers being the agents) also sees
    the agents that ended with it, where they stopped. Its pairs' classes (the paper's, or the judge's roles
    with ``rules``) weight the cones; ``codes`` and ``in_horizon`` keep them, and whether the target lies within
    the horizon, for the observers that ``keep`` them (the ships at sea).
    """
    E, O, K = x.shape[0], cols.size, others.shape[1]
    ocos, osin = np.empty((E, O)), np.empty((E, O))
    seen, cls = np.empty((E, O, K), np.bool_), np.empty((E, O, K), np.int64)
    for e in range(E):
        for o in range(O):
            c = cols[o]
            ox, oy, oh, own_speed = x[e, c], y[e, c], heading[e, c], speed[e, c]
            if trig[e, c, 0] == oh:  # the trigonometry of the last move (the same function, the same bits)
                sin_h, cos_h = trig[e, c, 1], trig[e, c, 2]
            else:
                cos_h, sin_h = math.cos(oh * DEG), math.sin(oh * DEG)
            ocos[e, o], osin[e, o] = cos_h, sin_h
            for k in range(K):
                j = others[o, k]
                dx, dy = x[e, j] - ox, y[e, j] - oy
                vis = active[e, o] and (moving[e, j] or (final[e, o] and j < O and final[e, j]))
                code = 0
                if vis:
                    if rules:
                        code = rules_class(
                            dx,
                            dy,
                            cos_h,
                            sin_h,
                            oh,
                            own_speed,
                            heading[e, j],
                            speed[e, j],
                            thresholds[0],
                            thresholds[1],
                            thresholds[2],
                            thresholds[3],
                            thresholds[4],
                        )
                    else:
                        code = colregs.classify_pair(dx, dy, cos_h, sin_h, oh, own_speed, heading[e, j],
                                                     speed[e, j], thresholds[0], thresholds[1], thresholds[2],
                                                     thresholds[3])  # fmt: skip
                seen[e, o, k], cls[e, o, k] = vis, code
                codes[e, o, k] = code if keep[e, o] else 0
                in_horizon[e, o, k] = vis and keep[e, o] and dx * dx + dy * dy <= horizon2
    grid_kernel(grids, x, y, heading, cols, ocos, osin, goal_x, goal_y, static_x, static_y, x, y, heading, speed,
                others, seen, cls, active, T, p, lookup, centers, basis, weights)  # fmt: skip
