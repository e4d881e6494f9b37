"""The timed figures: one stepper per simulator (ours and the peers'), each timed for a while after a warm-up,
in interleaved rounds (:func:`run_figures`)."""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["FIGURES", "FIGURE_NAMES", "Figure", "build_figure", "run_figures", "set_torch_threads", "time_steps"]

Stepper = Callable[[], int]
"""One timed iteration; returns how many (agent-)steps it made."""

VECTOR_ENVS = 1024
VMAS_AGENTS = 4
ACTION_POOL = 64
"""Pre-drawn random action batches, cycled through by the vectorized figures."""
PEER_EXTRA = 'pip install "marine_pz[bench]"'


def time_steps(step: Stepper, seconds: float, warmup: float | None = None) -> float:
    """Call ``step`` repeatedly for about ``seconds`` of wall-clock time, after a warm-up, and return its rate.

    Args:
        step: one iteration; returns the number of steps it made.
        seconds: how long to time, at least one call.
        warmup: untimed warm-up in seconds, at least one call; ``min(0.5, seconds / 4)`` if None.

    Returns:
        Steps per second over the timed calls.
    """
    warmup = min(0.5, seconds / 4) if warmup is None else warmup
    end = time.perf_counter() + warmup
    step()
    while time.perf_counter() < end:
        step()
    done = 0
    start = time.perf_counter()
    end = start + seconds
    while True:
        done += step()
        now = time.perf_counter()
        if now >= end:
            return done / (now - start)


def set_torch_threads() -> None:
    """Limit torch to one thread, if torch is installed."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


def _vector_stepper(seed: int) -> Stepper:
    """The batched core of the paper world: step and build every grid, 1024 environments."""
    from marine_pz.core.config import EnvConfig
    from marine_pz.world import World

    rng = np.random.default_rng(seed)
    world = World(EnvConfig(), VECTOR_ENVS, rng=rng, auto_reset="env")
    world.reset()
    pool = [rng.integers(0, 5, (VECTOR_ENVS, world.n_agents)) for _ in range(ACTION_POOL)]
    actions = itertools.cycle(pool)
    per_step = VECTOR_ENVS * world.n_agents
    held: dict[str, np.ndarray] = {}

    def step() -> int:
        world.step(next(actions))
        held["grids"] = world.observe()  # kept referenced until the next step, as a user's loop would
        return per_step

    return step


def parallel_stepper(env: Any, seed: int) -> Stepper:
    """A PettingZoo ``ParallelEnv`` under random discrete actions, reset whenever no agent is left.

    Args:
        env: the environment; every action space is ``Discrete``.
        seed: seeds the first reset and the action Generator.

    Returns:
        One step (with a reset first when needed); it returns ``len(actions)``.
    """
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    n_actions = {a: int(env.action_space(a).n) for a in env.possible_agents}

    def step() -> int:
        if not env.agents:
            env.reset()
        agents = env.agents
        draws = rng.integers(0, [n_actions[a] for a in agents]).tolist()
        env.step(dict(zip(agents, draws, strict=True)))
        return len(agents)

    return step


def _marine_single_stepper(seed: int) -> Stepper:
    """``marine_pz.parallel_env()``: one agent, 3 random movers, 3 static obstacles."""
    import marine_pz

    return parallel_stepper(marine_pz.parallel_env(), seed)


def _marine_multi_stepper(seed: int) -> Stepper:
    """``marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3)``."""
    import marine_pz

    return parallel_stepper(marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3), seed)


def _marine_shield_stepper(seed: int) -> Stepper:
    """``marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3, shield="enforce")``: the Rules' shield's
    duties, masks and overrides on every step (SPEC §11)."""
    import marine_pz

    return parallel_stepper(marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3, shield="enforce"), seed)


def _mpe2_stepper(seed: int) -> Stepper:
    """MPE2 ``simple_spread_v3.parallel_env(N=3)`` with its default discrete actions."""
    from mpe2 import simple_spread_v3

    return parallel_stepper(simple_spread_v3.parallel_env(N=3), seed)


def _vmas_stepper(seed: int) -> Stepper:
    """VMAS ``navigation``: 1024 environments of 4 agents on the CPU, continuous random actions."""
    import torch
    import vmas

    torch.set_num_threads(1)
    env = vmas.make_env(
        scenario="navigation",
        num_envs=VECTOR_ENVS,
        device="cpu",
        continuous_actions=True,
        n_agents=VMAS_AGENTS,
        seed=seed,
    )
    env.reset()
    pool = [[env.get_random_action(agent) for agent in env.agents] for _ in range(ACTION_POOL)]
    actions = itertools.cycle(pool)
    per_step = VECTOR_ENVS * len(env.agents)

    def step() -> int:
        env.step(next(actions))
        return per_step

    return step


@dataclass(frozen=True)
class Figure:
    """One benchmark figure."""

    name: str
    """Its key in the JSON line."""
    unit: str
    setup: str
    """What is timed, for the readable line."""
    make: Callable[[int], Stepper]
    """Builds the environment from a seed and returns one timed iteration."""
    peer: bool = False
    """A peer simulator from the ``bench`` extra: not installed means ``null``, not an error."""


FIGURES: tuple[Figure, ...] = (
    Figure(
        "vector_agent_steps_per_s",
        "agent-steps/s",
        f"core World(EnvConfig(), {VECTOR_ENVS}, auto_reset='env'), 1 agent/3 movers/3 static, step + observe",
        _vector_stepper,
    ),
    Figure(
        "parallel_single_steps_per_s",
        "steps/s",
        "marine_pz.parallel_env(), 1 agent/3 movers/3 static, resets included",
        _marine_single_stepper,
    ),
    Figure(
        "parallel_multi_agent_steps_per_s",
        "agent-steps/s",
        "marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3), resets included",
        _marine_multi_stepper,
    ),
    Figure(
        "parallel_shield_steps_per_s",
        "agent-steps/s",
        'marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3, shield="enforce"), resets included',
        _marine_shield_stepper,
    ),
    Figure(
        "mpe2_simple_spread_agent_steps_per_s",
        "agent-steps/s",
        "mpe2 simple_spread_v3.parallel_env(N=3), discrete, resets included",
        _mpe2_stepper,
        peer=True,
    ),
    Figure(
        "vmas_navigation_agent_steps_per_s",
        "agent-steps/s",
        f"vmas navigation, {VECTOR_ENVS} envs x {VMAS_AGENTS} agents, cpu, continuous, no resets",
        _vmas_stepper,
        peer=True,
    ),
)
FIGURE_NAMES = tuple(f.name for f in FIGURES)


def build_figure(figure: Figure, seed: int = 0) -> Stepper | None:
    """Build one figure's stepper, or None (with a printed note) when it is a peer that is not installed.

    Raises:
        RuntimeError: a peer is installed but does not offer what the figure times (another major API, e.g.
            MPE2 1.2, which renamed ``simple_spread_v3``): that is an error, not a ``null``.
    """
    try:
        return figure.make(seed)
    except ImportError as err:
        if not figure.peer:
            raise
        if isinstance(err, ModuleNotFoundError):
            print(f"{figure.name}: null ({err.name or err} not installed; {PEER_EXTRA} installs it)", flush=True)
            return None
        raise RuntimeError(
            f"{figure.name}: {err.name or 'a peer'} is installed but cannot be used ({err}); "
            f"{PEER_EXTRA} installs the versions this benchmark times"
        ) from err


def run_figures(figures: Sequence[Figure], seconds: float, rounds: int = 3, seed: int = 0) -> dict[str, float | None]:
    """Time every figure in ``rounds`` interleaved rounds of ``seconds / rounds`` each and keep its best round.

    Interleaving puts every figure, ours and the peers', under the same machine conditions, and the best round
    is the least disturbed by whatever else the machine did meanwhile.

    Returns:
        The best rate of each figure by name, None for a peer that is not installed.
    """
    steppers = {f.name: build_figure(f, seed) for f in figures}
    best: dict[str, float | None] = {f.name: None for f in figures}
    for _ in range(rounds):
        for f in figures:
            step = steppers[f.name]
            if step is not None:
                rate = time_steps(step, seconds / rounds)
                best[f.name] = rate if best[f.name] is None else max(best[f.name], rate)
    for f in figures:
        if best[f.name] is not None:
            print(f"{f.name}: {best[f.name]:,.0f} {f.unit}  [{f.setup}; best of {rounds} x {seconds / rounds:g} s]",
                  flush=True)  # fmt: skip
    return best
