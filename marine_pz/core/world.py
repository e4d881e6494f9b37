"""The batched simulator: E environments × N ships held as ``(E, N, ...)`` arrays (SPEC §2-4, §9).

Ships come in three roles. The ``A`` agents and ``M`` movers are the *moving ships*, held together as
``(E, A + M)`` arrays with the agents first; the ``S`` static obstacles are ``(E, S)`` positions. Agents
are steered by actions; movers are ``random`` (paper: a new rudder angle with probability 0.05 per step),
``constant`` (their rudder never changes) or ``policy`` (steered by actions given to :meth:`World.step`).

A ``policy`` mover is traffic driven by a trained policy (:mod:`marine_pz.core.traffic`, which
:class:`marine_pz.rl.PolicyMovers` implements): it has a goal of its own and sees its own collision grid
(:meth:`World.observe_movers`), but its episode never ends. When
it reaches its goal it is given a new one, drawn like a spawn point; like every mover it wraps at the edges
and is not stopped by collisions (only the agents' outcomes are judged).

One step (Δt = 1 s): agents apply their actions, random movers may draw a new rudder, every moving ship
follows the Nomoto model and moves along its new heading, movers that leave the arena reappear on the
opposite edge, and every live agent's episode-end conditions are checked in SPEC §4's order (wall, static,
ship, goal, timeout). A finished agent leaves the world: it is no longer seen nor collided with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from marine_pz.core import colregs
from marine_pz.core.config import MOVER_BEHAVIORS, EnvConfig
from marine_pz.core.dynamics import dynamics_constants, move_ships, wrap_movers
from marine_pz.core.geometry import at_risk, closing_quantities, judge_constants, pair_geometry, rules_class
from marine_pz.core.grid import GridLayout, grid_kernel, tally
from marine_pz.core.jit import DEG, kernel
from marine_pz.core.judge import JudgeTracker
from marine_pz.core.scenario import Scenario
from marine_pz.core.traffic import Traffic

__all__ = ["AUTO_RESET_MODES", "OUTCOME_NAMES", "StepResult", "World"]

OUTCOME_NAMES: tuple[str | None, ...] = (None, "wall", "static", "ship", "goal", "timeout")
"""Outcome name of each integer code; 0 while a ship's episode goes on."""
RUNNING, WALL, STATIC, SHIP, GOAL, TIMEOUT = range(6)
AUTO_RESET_MODES = (None, "env", "ship")
_RANDOM, _CONSTANT, _POLICY = (MOVER_BEHAVIORS.index(b) for b in ("random", "constant", "policy"))
_MAX_SPAWN_TRIES = 10_000
_FAIR_CANDIDATES = 32
"""Candidate worlds drawn at once per environment under fair starts."""


@dataclass(frozen=True)
class StepResult:
    """What one :meth:`World.step` returns; every array is ``(E, A)`` unless noted."""

    reward: np.ndarray
    """float32 rewards of this step (0 for agents that had already finished)."""
    terminated: np.ndarray
    """bool, the agent's episode ended this step by wall, static, ship or goal."""
    truncated: np.ndarray
    """bool, the agent's episode ended this step by timeout."""
    outcome: np.ndarray
    """int8 outcome codes of this step (``OUTCOME_NAMES``), 0 where nothing ended."""
    steps: np.ndarray
    """int32, each agent's episode length at this step (before any auto-reset)."""
    env_done: np.ndarray
    """(E,) bool, no agent of the environment is left (before any auto-reset)."""
    colreg_violations: np.ndarray | None = None
    """int32, the number of COLREG violations the judge charged to each agent in this step (already in
    ``reward``; which ones: :attr:`World.colreg_charges`); None when the config has no COLREG penalty."""


class World:
    """E environments of the marine_pz world, stepped together.

    Args:
        config: the environment config.
        n_envs: number of environments E.
        rng: the one random generator of the world (spawning, random movers, edge wrap).
        scenario: if given, every reset starts from exactly this state; its counts and size must match the
            config (see :meth:`marine_pz.core.scenario.Scenario.config_fields`).
        auto_reset: ``None`` (finished environments stay finished until :meth:`reset`), ``"env"`` (an
            environment is reset as soon as none of its agents is left) or ``"ship"`` (a finished agent is
            respawned at once with a new start and goal; random worlds only).
        mover_config: the config whose grid and COLREG sections the ``policy`` movers see
            (:meth:`observe_movers`): traffic steered by a policy trained on another grid or COLREG encoding
            than the agents' (``marine_pz.rl.PolicyMovers.view`` builds it); None: ``traffic``'s view of
            ``config``, or ``config``.
        traffic: what steers the ``policy`` movers (:class:`marine_pz.core.traffic.Traffic`, e.g.
            ``marine_pz.rl.PolicyMovers``): the world asks it for their actions at every :meth:`step` and resets
            it when every environment starts anew. None: :meth:`step` takes them as ``mover_actions``.
    """

    def __init__(
        self,
        config: EnvConfig,
        n_envs: int = 1,
        *,
        rng: np.random.Generator | None = None,
        scenario: Scenario | None = None,
        auto_reset: str | None = None,
        mover_config: EnvConfig | None = None,
        traffic: Traffic | None = None,
    ) -> None:
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
        if auto_reset not in AUTO_RESET_MODES:
            raise ValueError(f"auto_reset must be one of {AUTO_RESET_MODES}, got {auto_reset!r}")
        if scenario is not None:
            fixed = scenario.config_fields()
            flat = config.to_flat()
            clash = {k: (flat[k], v) for k, v in fixed.items() if flat[k] != v}
            if clash:
                raise ValueError(f"config does not match the scenario: {clash} (config, scenario)")
            if auto_reset == "ship":
                raise ValueError("auto_reset='ship' respawns ships at random and cannot be used with a scenario")
        self.config = config
        self.n_envs = E = int(n_envs)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.scenario = scenario
        self.auto_reset = auto_reset
        self.layout = GridLayout.from_config(config)
        if traffic is not None and not isinstance(traffic, Traffic):
            raise TypeError(f"traffic must be a marine_pz.core.traffic.Traffic, got {type(traffic).__name__}")
        self.traffic = traffic
        if mover_config is None and traffic is not None:
            mover_config = traffic.view(config)
        self.mover_config = config if mover_config is None else mover_config
        self.mover_layout = self.layout if mover_config is None else GridLayout.from_config(mover_config)
        w = config.world
        self.n_agents, self.n_movers, self.n_static = A, M, S = w.n_agents, w.n_movers, w.n_static
        behaviors = scenario.mover_behavior if scenario is not None else (w.mover_behavior,) * M
        self.mover_behavior = np.array([MOVER_BEHAVIORS.index(b) for b in behaviors], dtype=np.int8)  # (M,)
        self.n_policy_movers = int(np.sum(self.mover_behavior == _POLICY))
        if traffic is not None and not self.n_policy_movers:
            raise ValueError("traffic was given, but this world has no 'policy' movers")
        self.agent_names = tuple(f"ship_{i}" for i in range(A))
        self.mover_names = tuple(f"mover_{j}" for j in range(M))

        N = A + M
        self.x = np.zeros((E, N))  # m, east
        self.y = np.zeros((E, N))  # m, north
        self.heading = np.zeros((E, N))  # deg, nautical
        self.speed = np.zeros((E, N))  # m/s
        self.rudder = np.zeros((E, N))  # deg, starboard positive
        self.rate = np.zeros((E, N))  # deg/s, rate of turn
        self.goal_x = np.zeros((E, A))  # m
        self.goal_y = np.zeros((E, A))  # m
        self.static_x = np.zeros((E, S))  # m
        self.static_y = np.zeros((E, S))  # m
        P = self.n_policy_movers
        self.mover_goal_x = np.zeros((E, P))  # m, goals of the policy movers
        self.mover_goal_y = np.zeros((E, P))  # m
        self.episode = np.zeros(E, dtype=np.int64)  # resets of each environment so far
        self.alive = np.zeros((E, A), dtype=bool)
        self.steps = np.zeros((E, A), dtype=np.int32)  # steps of each agent's current episode
        self.outcome = np.zeros((E, A), dtype=np.int8)  # final outcome of each agent's episode
        # The agents whose episode ended in the last step: observe() still draws their final grid. reset() and
        # set_state() clear it; code that sets the ships' arrays by hand should clear it too.
        self.just_ended = np.zeros((E, A), dtype=bool)
        self._not_self = ~np.eye(A, N, dtype=bool)  # agent i is moving ship i
        # The (agent, other moving ship) pairs: agent a's k-th other ship is moving ship pair_others[a, k].
        others = [[j for j in range(N) if j != a] for a in range(A)]
        self.pair_others = np.array(others, dtype=np.intp).reshape(A, N - 1)
        self._rows = np.arange(A)[:, None]
        self._agent_cols = np.arange(A)
        # The last observation's COLREG code and horizon flag of each (agent, other moving ship) pair, in the
        # pair order of ``pair_others``; ``classes`` and ``in_horizon`` spread them over (agent, moving ship).
        self.pair_classes = np.zeros((E, A, N - 1), dtype=np.int8)
        self.pair_in_horizon = np.zeros((E, A, N - 1), dtype=bool)
        self._moving = np.ones((E, N), dtype=bool)  # moving ships still in the world; [:, :A] = alive
        self._random_mover = self.mover_behavior == _RANDOM
        self._policy_cols = A + np.flatnonzero(self.mover_behavior == _POLICY)  # moving-ship index of each
        self._mover_others = np.array(
            [[j for j in range(N) if j != c] for c in self._policy_cols], dtype=np.intp
        ).reshape(P, N - 1)
        ep = config.episode
        reward_of = np.zeros(len(OUTCOME_NAMES), dtype=np.float32)  # reward of each outcome code
        reward_of[[WALL, STATIC, SHIP]] = ep.collision_reward
        reward_of[GOAL], reward_of[TIMEOUT] = ep.goal_reward, ep.timeout_reward
        self._reward_of = reward_of
        self._outcome_constants = np.array([0.5 * w.arena_size, w.hitbox_radius**2, w.goal_radius**2, ep.max_steps])
        self._dynamics = dynamics_constants(config.dynamics)
        self._no_draws = np.zeros((max(E, 1), 0))
        # Each ship's heading (deg) with its sine and cosine, as the last move computed them; a heading set
        # otherwise (a reset, a state loaded) differs from the one kept, whose trigonometry is then recomputed.
        self._trig = np.full((E, N, 3), np.nan)
        self._no_mover_actions = np.zeros((E, 0), dtype=np.int64)
        self._views = {None: self._view_arrays(config, self.layout, S, N)}
        if mover_config is not None:
            self._views["movers"] = self._view_arrays(mover_config, self.mover_layout, S, N)
        # The COLREG reward shaping: the judge (SPEC §10) follows every (agent, moving ship) pair.
        self.judge = JudgeTracker(E, A, N, config.judge, jump=0.5 * w.arena_size) if ep.colreg_penalty > 0 else None
        self.colreg_charges = np.zeros((E, A, N), dtype=np.int16)
        """The judge's charges of the last step: per (agent, moving ship) pair, the bit mask of the violations
        (``marine_pz.core.judge.VIOLATION_NAMES``) that became certain in it; zero without a COLREG penalty."""
        fair = w.fair_start
        self.fair_start = fair == "always" or (fair == "multi_agent" and A > 1)

    _STATE_FIELDS = (
        "x", "y", "heading", "speed", "rudder", "rate", "goal_x", "goal_y",
        "static_x", "static_y", "alive", "steps", "outcome", "mover_goal_x", "mover_goal_y", "episode",
    )  # fmt: skip
    _OPTIONAL_FIELDS = ("mover_goal_x", "mover_goal_y", "episode")  # absent from marine_pz 0.1 checkpoints

    def get_state(self) -> dict:
        """A copy of everything that evolves (ship arrays and the random generator), for checkpoints."""
        state = {name: getattr(self, name).copy() for name in self._STATE_FIELDS}
        state["rng"] = self.rng.bit_generator.state
        if self.judge is not None:
            state.update({f"judge_{k}": v for k, v in self.judge.state_dict().items()})
        return state

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` copy; shapes must match this world's.

        Raises:
            ValueError: a missing field or one of another shape, named.
        """
        needed = (*self._STATE_FIELDS, "rng")
        missing = [name for name in needed if name not in state and name not in self._OPTIONAL_FIELDS]
        if missing:
            raise ValueError(f"world state lacks field(s) {missing}")
        for name in self._STATE_FIELDS:
            current = getattr(self, name)
            if name not in state and name in self._OPTIONAL_FIELDS:
                if current.size and name != "episode":
                    raise ValueError(f"world state lacks field {name!r}, which this world's policy movers need")
                continue
            value = np.asarray(state[name])
            if value.shape != current.shape:
                raise ValueError(f"world state field {name!r} has shape {value.shape}, expected {current.shape}")
            setattr(self, name, value.astype(current.dtype, copy=True))
        self.rng.bit_generator.state = state["rng"]
        self.just_ended = np.zeros_like(self.alive)
        if self.judge is not None:
            prefix = "judge_"
            running = {k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)}
            if not running:
                raise ValueError("world state lacks the COLREG judge's running encounters, which colreg_penalty needs")
            self.judge.load_state_dict(running)

    # ------------------------------------------------------------------ spawning
    def reset(self, env_mask: np.ndarray | None = None) -> None:
        """Start new episodes in the environments selected by ``env_mask`` ((E,) bool; all if None)."""
        idx = np.arange(self.n_envs) if env_mask is None else np.flatnonzero(env_mask)
        if idx.size == 0:
            return
        if self.scenario is not None:
            self._place_scenario(idx)
        else:
            self._spawn_random(idx)
        _start_episodes(idx, self.rate, self.alive, self.just_ended, self.steps, self.outcome, self.episode,
                        self.colreg_charges)  # fmt: skip
        if self.judge is not None:
            fresh = np.zeros(self._moving.shape, dtype=bool)
            fresh[idx] = True
            self.judge.restart(self._ship_states(), fresh, fresh)
        if self.traffic is not None and env_mask is None:  # (a restart of some environments: the traffic sees
            self.traffic.reset(self)  # their episode counters change)

    def _place_scenario(self, idx: np.ndarray) -> None:
        sc = self.scenario
        state = np.concatenate([sc.agent_state, sc.mover_state])  # (N, 5): agents first, as the world
        for k, arr in enumerate((self.x, self.y, self.heading, self.speed, self.rudder)):
            arr[idx] = state[:, k]
        self.goal_x[idx], self.goal_y[idx] = sc.agent_goal[:, 0], sc.agent_goal[:, 1]
        self.static_x[idx], self.static_y[idx] = sc.static_xy[:, 0], sc.static_xy[:, 1]
        if self.n_policy_movers:
            goals = sc.mover_goal[self.mover_behavior == _POLICY]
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
        _place_spawns(rows, drawn["x"], drawn["y"], drawn["gx"], drawn["gy"], drawn["sx"], drawn["sy"], heading,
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

    # ------------------------------------------------------------------ stepping
    def step(self, actions: np.ndarray, mover_actions: np.ndarray | None = None) -> StepResult:
        """Advance every environment by one step.

        Args:
            actions: ``(E, A)`` integer actions in [0, 5); entries of finished agents are ignored.
            mover_actions: ``(E, P)`` actions of the P ``policy`` movers, in mover order; required iff P > 0 and
                the world has no ``traffic`` (which gives them otherwise).

        Returns:
            The :class:`StepResult` of this step. With ``auto_reset`` on, finished environments (or ships)
            have already started anew when this returns.
        """
        actions = _check_actions(actions, (self.n_envs, self.n_agents), "actions")
        if self.traffic is not None:
            if mover_actions is not None:
                raise ValueError("this world's traffic steers its policy movers: pass no mover_actions")
            mover_actions = self.traffic(self)
        return self._advance(actions, mover_actions)

    def _advance(self, actions: np.ndarray, mover_actions: np.ndarray | None) -> StepResult:
        """:meth:`step` with ``actions`` already checked: an ``(E, A)`` integer array in [0, 5)."""
        E, A, M = self.n_envs, self.n_agents, self.n_movers
        w = self.config.world
        alive = self.alive
        if self.n_policy_movers:
            if mover_actions is None:
                raise ValueError(f"this world has {self.n_policy_movers} policy movers: pass mover_actions")
            mover_actions = _check_actions(mover_actions, (E, self._policy_cols.size), "mover_actions")
        elif mover_actions is not None and np.size(mover_actions):
            raise ValueError("mover_actions given, but this world has no policy movers")
        else:
            mover_actions = self._no_mover_actions
        # Every environment draws its movers' rudder changes (whether random movers or not), then the changes.
        draw = self.rng.random((E, M)) if M else self._no_draws
        new_rudder = self.rng.uniform(-self.config.dynamics.rudder_max, self.config.dynamics.rudder_max, (E, M)) \
            if M else self._no_draws  # fmt: skip
        n_x, n_y = move_ships(self.x, self.y, self.heading, self.speed, self.rudder, self.rate, alive, actions,
                              self.steps, draw, new_rudder, w.mover_rudder_change_prob, self._random_mover,
                              self._policy_cols, mover_actions, self._dynamics, w.arena_size, self._trig)  # fmt: skip
        if n_x or n_y:  # movers that left the arena reappear on the opposite edge (paper §4.1)
            size = w.arena_size
            draws_x = self.rng.uniform(0.0, size, n_x) if n_x else self._no_draws[0]
            draws_y = self.rng.uniform(0.0, size, n_y) if n_y else self._no_draws[0]
            wrap_movers(self.x, self.y, A, size, draws_x, draws_y)
        if self.n_policy_movers:
            self._renew_mover_goals()

        self._moving[:, :A] = alive
        outcome, reward, terminated, truncated, env_done = self._check_outcomes(alive)
        ended = self.just_ended
        violations = None
        if self.judge is not None:
            violations = self._judge_step(alive, ended, env_done)
            reward = reward - np.float32(self.config.episode.colreg_penalty) * violations.astype(np.float32)
        result = StepResult(
            reward=reward,
            terminated=terminated,
            truncated=truncated,
            outcome=outcome,
            steps=self.steps.copy(),
            env_done=env_done,
            colreg_violations=violations,
        )
        if self.auto_reset == "env" and np.count_nonzero(env_done):
            self.reset(env_done)
        elif self.auto_reset == "ship" and np.count_nonzero(ended):
            self._respawn_agents(ended)
            if self.judge is not None:
                fresh = np.zeros(self._moving.shape, dtype=bool)
                fresh[:, :A] = ended
                self.judge.restart(self._ship_states(), fresh, fresh)
        return result

    def _renew_mover_goals(self) -> None:
        """A policy mover within the goal radius of its goal is given a new one."""
        cols = self._policy_cols
        x, y = self.x[:, cols], self.y[:, cols]
        reached = (x - self.mover_goal_x) ** 2 + (y - self.mover_goal_y) ** 2 <= self.config.world.goal_radius**2
        if reached.any():
            gx, gy = self._new_mover_goals(x[reached][None], y[reached][None])
            self.mover_goal_x[reached], self.mover_goal_y[reached] = gx[0], gy[0]

    def _judge_step(self, alive: np.ndarray, ended: np.ndarray, env_done: np.ndarray) -> np.ndarray:
        """Give the judge the state after the move; ``(E, A)`` int32 count of the violations it charged to each
        agent in this step (kept, per pair, in :attr:`colreg_charges`).

        The judge sees the steps the evaluation records: the initial state of every episode (:meth:`reset`)
        and the state after every step, in which a ship that ends is present for the last time. A reset
        environment's ships, and a respawned agent, start new tracks at their new initial state.
        """
        A = self.n_agents
        present = np.ones_like(self._moving)
        present[:, :A] = alive
        leaving = np.zeros_like(self._moving)
        leaving[:, :A] = ended
        if self.auto_reset == "env":
            leaving |= env_done[:, None]  # the movers of a finished environment are drawn anew
        verdicts = self.judge.update(self._ship_states(), present, leaving)
        self.colreg_charges = verdicts.charged
        return verdicts.counts().astype(np.int32)

    def _ship_states(self) -> np.ndarray:
        """``(E, N, 4)`` x, y, heading, speed of the moving ships (the evaluation's trajectory records)."""
        return np.stack([self.x, self.y, self.heading, self.speed], axis=-1)

    def _check_outcomes(self, alive: np.ndarray) -> tuple[np.ndarray, ...]:
        """Each live agent's outcome after the move, in SPEC §4's order (safety first), recorded: the agents that
        ended leave :attr:`alive` and enter :attr:`just_ended`.

        Returns:
            ``(outcome, reward, terminated, truncated, env_done)``: the (E, A) int8 outcome codes of this step,
            their float32 rewards, whether each ended by wall, static, ship or goal, or by the timeout, and the
            (E,) environments with no agent left.
        """
        E, A = self.alive.shape
        outcome, reward = np.empty((E, A), np.int8), np.empty((E, A), np.float32)
        terminated, truncated = np.empty((E, A), bool), np.empty((E, A), bool)
        env_done, self.just_ended, self.alive = np.empty(E, bool), np.empty((E, A), bool), np.empty((E, A), bool)
        _outcomes(self.x, self.y, self.static_x, self.static_y, self.goal_x, self.goal_y, alive, self._moving,
                  self.steps, self._outcome_constants, self._reward_of, outcome, reward, self.outcome, self.alive,
                  self.just_ended, terminated, truncated, env_done)  # fmt: skip
        return outcome, reward, terminated, truncated, env_done

    # ------------------------------------------------------------------ observing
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
        (:func:`marine_pz.core.grid.tally`) and its grid layout."""
        c, g = config.colreg, config.grid
        thresholds = colregs.thresholds(c, g.horizon) if c.colreg_reading == "paper" else judge_constants(config.judge)
        return (int(c.colreg_reading == "rules"), thresholds, tally(S, N - 1, g.n_predictions), *layout.arrays)

    @property
    def ship_names(self) -> tuple[str, ...]:
        """Names of the moving ships, agents first: ``ship_i`` then ``mover_j``."""
        return self.agent_names + self.mover_names


def _check_actions(actions: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.asarray(actions)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if arr.size and arr.dtype.kind not in "iu":
        # Integer-valued floats pass (some libraries hand actions over as floats); bools, NaN and fractions do not.
        whole = arr.dtype.kind == "f" and bool(np.isfinite(arr).all()) and bool((arr == np.floor(arr)).all())
        if not whole:
            raise ValueError(f"{name} must be integers in [0, 5), got {arr.ravel()[:8]}")
        arr = arr.astype(np.int64)
    checked = np.ascontiguousarray(arr, dtype=np.int64)
    if (arr.dtype.kind == "u" and arr.size and arr.max() >= 5) or _outside(checked.reshape(-1), 5):
        out_of_range = (arr < 0) | (arr >= 5)
        raise ValueError(f"{name} must be integers in [0, 5), got {arr[out_of_range].ravel()[:8].tolist()}")
    return checked


@kernel
def _outside(values, n):
    """Whether some value lies outside [0, n)."""
    for k in range(values.size):
        if values[k] < 0 or values[k] >= n:
            return True
    return False


@kernel
def _outcomes(x, y, static_x, static_y, goal_x, goal_y, alive, moving, steps, p, reward_of, outcome, reward,
              final_outcome, still, ended, terminated, truncated, env_done):  # fmt: skip
    """The outcome of each live agent after the move, in SPEC §4's order: wall, static, ship, goal, timeout.

    Args:
        x, y: (E, N) the moving ships; static_x, static_y: (E, S); goal_x, goal_y, alive, steps: (E, A).
        moving: (E, N) the moving ships in the world (the agents alive before the move).
        p: half the arena, the hitbox radius squared, the goal radius squared, the step limit.
        reward_of: (6,) float32 reward of each outcome code.
        outcome, reward: (E, A) outputs: this step's outcome codes and their rewards.
        final_outcome: (E, A) each agent's final outcome, set where it ended.
        still, ended: (E, A) outputs: alive after this step, ended in it; terminated, truncated: ended by wall,
            static, ship or goal, and by the timeout. env_done: (E,) output.
    """
    E, A = alive.shape
    N, S = x.shape[1], static_x.shape[1]
    half, hit2, goal2, max_steps = p[0], p[1], p[2], p[3]
    for e in range(E):
        left = False
        for a in range(A):
            code = RUNNING
            if alive[e, a]:
                ax, ay = x[e, a], y[e, a]
                if max(abs(ax - half), abs(ay - half)) > half:
                    code = WALL
                else:
                    for k in range(S):
                        if (ax - static_x[e, k]) ** 2 + (ay - static_y[e, k]) ** 2 <= hit2:
                            code = STATIC
                            break
                if code == RUNNING:
                    for j in range(N):
                        if j != a and moving[e, j] and (ax - x[e, j]) ** 2 + (ay - y[e, j]) ** 2 <= hit2:
                            code = SHIP
                            break
                if code == RUNNING:
                    if (ax - goal_x[e, a]) ** 2 + (ay - goal_y[e, a]) ** 2 <= goal2:
                        code = GOAL
                    elif steps[e, a] >= max_steps:
                        code = TIMEOUT
            outcome[e, a] = code
            reward[e, a] = reward_of[code]
            ended[e, a] = code != RUNNING
            truncated[e, a] = code == TIMEOUT
            terminated[e, a] = code != RUNNING and code != TIMEOUT
            if code != RUNNING:
                final_outcome[e, a] = code
            still[e, a] = alive[e, a] and code == RUNNING
            left = left or still[e, a]
        env_done[e] = not left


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
def _start_episodes(rows, rate, alive, just_ended, steps, outcome, episode, charges):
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
def _place_spawns(rows, x, y, gx, gy, sx, sy, heading, agent_speed, mover_speed, mover_rudder, random_mover,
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
