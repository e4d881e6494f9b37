"""Spawning (SPEC §2, §9): random and fair starts of whole environments, the respawn of single agents, and the
goals of policy movers. :class:`Spawning` is the part of :class:`marine_pz.world.World` that places ships; it
works on the world's own arrays, random generator and config."""

from __future__ import annotations

import math

import numpy as np

from marine_pz.core.config import MOVER_BEHAVIORS
from marine_pz.core.jit import kernel
from marine_pz.rules.geometry import at_risk, closing_quantities, pair_geometry
from marine_pz.world.outcomes import RUNNING

__all__ = ["Spawning"]

POLICY = MOVER_BEHAVIORS.index("policy")
_MAX_SPAWN_TRIES = 10_000
_FAIR_CANDIDATES = 32
"""Candidate worlds drawn at once per environment under fair starts."""


class Spawning:
    """The spawning methods of :class:`marine_pz.world.World` (a part of its class, on its arrays)."""

    def _place_scenario(self, idx: np.ndarray) -> None:
        sc = self.scenario
        state = np.concatenate([sc.agent_state, sc.mover_state])  # (N, 5): agents first, as the world
        for k, arr in enumerate((self.x, self.y, self.heading, self.speed, self.rudder)):
            arr[idx] = state[:, k]
        self.goal_x[idx], self.goal_y[idx] = sc.agent_goal[:, 0], sc.agent_goal[:, 1]
        self.static_x[idx], self.static_y[idx] = sc.static_xy[:, 0], sc.static_xy[:, 1]
        if self.n_policy_movers:
            goals = sc.mover_goal[self.mover_behavior == POLICY]
            self.mover_goal_x[idx], self.mover_goal_y[idx] = goals[:, 0], goals[:, 1]

    def _uniform_xy(self, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        w = self.config.world
        lo, hi = w.spawn_margin, w.arena_size - w.spawn_margin
        return self.rng.uniform(lo, hi, shape), self.rng.uniform(lo, hi, shape)

    def _agent_speeds(self, shape: tuple[int, ...]) -> np.ndarray:
        d = self.config.dynamics
        if d.speed_step <= 0:
            return self.rng.uniform(d.speed_min, d.speed_max, shape)
        levels = math.floor((d.speed_max - d.speed_min) / d.speed_step + 1e-9) + 1
        return d.speed_min + d.speed_step * self.rng.integers(0, levels, shape)

    def _spawn_random(self, idx: np.ndarray) -> None:
        if self.fair_start:
            return self._spawn_fair(idx)
        A, M = self.n_agents, self.n_movers
        pending = idx
        for _ in range(_MAX_SPAWN_TRIES):
            drawn, bad = self._draw_spawns(pending.size)
            if np.count_nonzero(bad):
                ok = pending[~bad]
                drawn = {k: v[~bad] for k, v in drawn.items()}
            else:
                ok = pending
            n_ok = ok.size
            heading = self.rng.uniform(0.0, 360.0, (n_ok, A + M))
            agent_speed, mover_speed = self._agent_speeds((n_ok, A)), self._mover_speeds((n_ok, M))
            self._place(ok, drawn, heading, agent_speed, mover_speed, self._mover_rudders(n_ok))
            pending = pending[bad]
            if pending.size == 0:
                return
        raise RuntimeError(
            f"could not spawn a valid episode in {_MAX_SPAWN_TRIES} tries: the world is too dense for its arena"
        )

    def _spawn_fair(self, idx: np.ndarray) -> None:
        """:meth:`_spawn_random` with fair starts: ``_FAIR_CANDIDATES`` candidate worlds are drawn at once for
        each pending environment (a fair start of many agents is rare: about one draw in 60 for 8 agents in
        the paper's arena), and each takes its first candidate that breaks no spawn rule."""
        A, M, K = self.n_agents, self.n_movers, _FAIR_CANDIDATES
        pending = idx
        for _ in range(_MAX_SPAWN_TRIES):
            B = pending.size
            drawn, bad = self._draw_spawns(B * K)
            heading = self.rng.uniform(0.0, 360.0, (B * K, A + M))
            agent_speed, mover_speed = self._agent_speeds((B * K, A)), self._mover_speeds((B * K, M))
            mover_rudder = self._mover_rudders(B * K)
            state = np.stack([drawn["x"], drawn["y"], heading, np.concatenate([agent_speed, mover_speed], 1)], -1)
            bad |= self._unfair(state, np.ones(A, dtype=bool), np.ones((B * K, A + M), dtype=bool))
            good = ~bad.reshape(B, K)
            found = good.any(axis=1)
            pick = (np.arange(B) * K + good.argmax(axis=1))[found]
            ok = pending[found]
            self._place(ok, {k: v[pick] for k, v in drawn.items()}, heading[pick], agent_speed[pick],
                        mover_speed[pick], mover_rudder[pick])  # fmt: skip
            pending = pending[~found]
            if pending.size == 0:
                return
        raise RuntimeError(
            f"could not spawn a fair episode in {_MAX_SPAWN_TRIES} tries: the world is too dense for its arena"
        )

    def _draw_spawns(self, n: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """``n`` random draws of the agents' starts and goals, the movers' and the static obstacles' positions
        (m), and ``(n,)`` bool: the draws that break a spawn rule (:meth:`_spawn_conflicts`)."""
        A, M, S = self.n_agents, self.n_movers, self.n_static
        ax, ay = self._uniform_xy((n, A))
        gx, gy = self._uniform_xy((n, A))
        mx, my = self._uniform_xy((n, M))
        sx, sy = self._uniform_xy((n, S))
        x, y = np.concatenate([ax, mx], 1), np.concatenate([ay, my], 1)
        bad = self._spawn_conflicts(ax, ay, gx, gy, x, y, sx, sy, np.ones((n, A + M), dtype=bool))
        return {"x": x, "y": y, "gx": gx, "gy": gy, "sx": sx, "sy": sy}, bad

    def _place(self, rows, drawn, heading, agent_speed, mover_speed, mover_rudder) -> None:
        """Start the environments ``rows`` from their draws (:meth:`_draw_spawns`, headings, speeds and the movers'
        rudder draws), and give their policy movers goals."""
        place_spawns(rows, drawn["x"], drawn["y"], drawn["gx"], drawn["gy"], drawn["sx"], drawn["sy"], heading,
                      agent_speed, mover_speed, mover_rudder, self._random_mover, self.x, self.y, self.goal_x,
                      self.goal_y, self.static_x, self.static_y, self.heading, self.speed, self.rudder)  # fmt: skip
        self._place_mover_goals(rows)

    def _mover_speeds(self, shape: tuple[int, ...]) -> np.ndarray:
        w = self.config.world
        return self.rng.uniform(w.mover_speed_min, w.mover_speed_max, shape)

    def _mover_rudders(self, n: int) -> np.ndarray:
        """``(n, M)`` rudder draws of spawned movers (deg), uniform: a random mover keeps its draw (paper: a steady
        rudder until the next change); agents and the other movers start with the rudder at 0."""
        rmax = self.config.dynamics.rudder_max
        return self.rng.uniform(-rmax, rmax, (n, self.n_movers))

    def _place_mover_goals(self, rows: np.ndarray) -> None:
        if self.n_policy_movers:
            cols = self._policy_cols
            self.mover_goal_x[rows], self.mover_goal_y[rows] = self._new_mover_goals(self.x[rows][:, cols],
                                                                                     self.y[rows][:, cols])  # fmt: skip

    def _unfair(self, state: np.ndarray, own: np.ndarray, present: np.ndarray) -> np.ndarray:
        """(B,) bool: in ``(B, N, 4)`` states, one of the agents ``own`` ((A,) bool) is at risk of collision with
        another moving ship of ``present`` ((B, N) bool) (SPEC §10's test) or nearer to it than twice the judge's
        safe distance (``fair_start``)."""
        j = self.config.judge
        g = pair_geometry(state, self.n_agents, closing_quantities)
        pair = own[None, :, None] & present[:, None, :] & self._not_self
        return ((at_risk(g, j) | (g["r"] < 2.0 * j.safe_distance)) & pair).any(axis=(1, 2))

    def _new_mover_goals(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Goals for policy movers at ``x, y`` (B, P): spawn points, redrawn while within 3 goal radii."""
        gx, gy = self._uniform_xy(x.shape)
        far2 = (3.0 * self.config.world.goal_radius) ** 2
        near = (gx - x) ** 2 + (gy - y) ** 2 <= far2
        for _ in range(_MAX_SPAWN_TRIES):
            if not near.any():
                return gx, gy
            nx, ny = self._uniform_xy((int(near.sum()),))
            gx[near], gy[near] = nx, ny
            near = (gx - x) ** 2 + (gy - y) ** 2 <= far2
        raise RuntimeError(f"could not draw a policy mover's goal 3 goal radii away in {_MAX_SPAWN_TRIES} tries: "
                           "the arena is too small")  # fmt: skip

    def _spawn_conflicts(self, ax, ay, gx, gy, x, y, sx, sy, present, own=None) -> np.ndarray:
        """(B,) bool: some agent starts inside a hitbox or within its goal radius.

        ``ax, ay, gx, gy`` (B, A') agents and goals, agent i being moving ship ``own[i]`` (``arange(A)`` if
        None); ``x, y`` (B, N) moving ships with ``present`` (B, N) saying which count; ``sx, sy`` (B, S)
        statics.
        """
        w = self.config.world
        out = np.empty(len(ax), dtype=bool)
        own = self._agent_cols if own is None else own
        _spawn_conflicts(ax, ay, gx, gy, x, y, sx, sy, present, own, w.hitbox_radius**2, w.goal_radius**2, out)
        return out

    def _respawn_agents(self, mask: np.ndarray) -> None:
        """Give the agents selected by ``mask`` ((E, A) bool) a new random start and goal, one index at a time."""
        for a in np.flatnonzero(mask.any(axis=0)):
            pending = np.flatnonzero(mask[:, a])
            for _ in range(_MAX_SPAWN_TRIES):
                B = pending.size
                ax, ay = self._uniform_xy((B, 1))
                gx, gy = self._uniform_xy((B, 1))
                present = np.concatenate([self.alive[pending], np.ones((B, self.n_movers), bool)], 1)
                present[:, a] = False
                bad = self._spawn_conflicts(ax, ay, gx, gy, self.x[pending], self.y[pending], self.static_x[pending],
                                            self.static_y[pending], present, self._agent_cols[a : a + 1])  # fmt: skip
                ok = pending[~bad]
                self.x[ok, a], self.y[ok, a] = ax[~bad, 0], ay[~bad, 0]
                self.goal_x[ok, a], self.goal_y[ok, a] = gx[~bad, 0], gy[~bad, 0]
                self.heading[ok, a] = self.rng.uniform(0.0, 360.0, ok.size)
                self.speed[ok, a] = self._agent_speeds((ok.size,))
                self.rudder[ok, a] = 0.0
                self.rate[ok, a] = 0.0
                self.alive[ok, a] = True
                self.just_ended[ok, a] = False  # a new episode, as after reset()
                self.steps[ok, a] = 0
                self.outcome[ok, a] = RUNNING
                pending = pending[bad]
                if self.fair_start and ok.size:
                    own = np.arange(self.n_agents) == a
                    present = np.concatenate([self.alive[ok], np.ones((ok.size, self.n_movers), bool)], 1)
                    state = np.stack([v[ok] for v in (self.x, self.y, self.heading, self.speed)], axis=-1)
                    pending = np.concatenate([pending, ok[self._unfair(state, own, present)]])
                if pending.size == 0:
                    break
            else:
                raise RuntimeError(f"could not respawn agent {a} in {_MAX_SPAWN_TRIES} tries: the world is too dense")


@kernel
def _spawn_conflicts(ax, ay, gx, gy, x, y, sx, sy, present, own, hit2, goal2, out):
    """``out[b]``: in draw b some agent i (moving ship ``own[i]``) starts within the hitbox radius of a static
    obstacle or of another present moving ship (squared radius ``hit2``), or within its goal radius
    (``goal2``)."""
    B, A = ax.shape
    for b in range(B):
        bad = False
        for i in range(A):
            px, py = ax[b, i], ay[b, i]
            for k in range(sx.shape[1]):
                bad |= (px - sx[b, k]) ** 2 + (py - sy[b, k]) ** 2 <= hit2
            for j in range(x.shape[1]):
                if j != own[i] and present[b, j]:
                    bad |= (px - x[b, j]) ** 2 + (py - y[b, j]) ** 2 <= hit2
            bad |= (px - gx[b, i]) ** 2 + (py - gy[b, i]) ** 2 <= goal2
        out[b] = bad


@kernel
def start_episodes(rows, rate, alive, just_ended, steps, outcome, episode, charges):
    """The environments ``rows`` start new episodes: no rate of turn, every agent alive and running, one more
    episode counted, no COLREG charge."""
    for e in rows:
        rate[e] = 0.0
        alive[e] = True
        just_ended[e] = False
        steps[e] = 0
        outcome[e] = RUNNING
        episode[e] += 1
        charges[e] = 0


@kernel
def place_spawns(rows, x, y, gx, gy, sx, sy, heading, agent_speed, mover_speed, mover_rudder, random_mover,
                  world_x, world_y, world_gx, world_gy, world_sx, world_sy, world_heading, world_speed,
                  world_rudder):  # fmt: skip
    """Write the drawn starts of the environments ``rows`` into the world's arrays: positions, goals, static
    obstacles, headings, the agents' and movers' speeds, and the rudders (0 but for random movers)."""
    A = gx.shape[1]
    for i in range(rows.size):
        e = rows[i]
        for j in range(x.shape[1]):
            world_x[e, j], world_y[e, j], world_heading[e, j] = x[i, j], y[i, j], heading[i, j]
            if j < A:
                world_speed[e, j], world_rudder[e, j] = agent_speed[i, j], 0.0
            else:
                world_speed[e, j] = mover_speed[i, j - A]
                world_rudder[e, j] = mover_rudder[i, j - A] if random_mover[j - A] else 0.0
        for j in range(A):
            world_gx[e, j], world_gy[e, j] = gx[i, j], gy[i, j]
        for k in range(sx.shape[1]):
            world_sx[e, k], world_sy[e, k] = sx[i, k], sy[i, k]
