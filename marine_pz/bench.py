"""Throughput of marine_pz and two peer multi-agent simulators, on one CPU thread.

Run ``python -m marine_pz.bench [--json] [--seconds S] [--rounds R] [--only NAME ...]``. Each figure gets a
short warm-up, then is timed with :func:`time.perf_counter` for about ``S`` wall-clock seconds (default 3),
split into ``R`` rounds (default 3) interleaved with the other figures', and its best round is reported: ours
and the peers' are measured under the same machine conditions. One readable line is printed per figure
(value, unit and setup), after the machine; with ``--json`` one JSON line comes last, holding every figure by
the names below plus ``"machine"``.

Figures:

* ``vector_agent_steps_per_s``: the batched core, ``World(EnvConfig(), 1024, auto_reset="env")`` of the
  paper world (1 agent, 3 random movers, 3 static obstacles). Each timed iteration is
  ``world.step(actions); grids = world.observe()``: random ``(1024, 1)`` integer actions, drawn before the
  timed loop, and every agent's collision grid built on every step. Agent-steps/s = 1024 · 1 · iterations /
  elapsed.
* ``parallel_single_steps_per_s``: the PettingZoo ``marine_pz.parallel_env()`` (one agent), random actions
  from a seeded numpy Generator, ``reset()`` (counted in the time) whenever ``env.agents`` is empty; steps/s.
* ``parallel_multi_agent_steps_per_s``: the same loop over ``marine_pz.parallel_env(n_agents=8, n_movers=0,
  n_static=3)``; agent-steps/s, the sum of ``len(actions)`` over the steps.
* ``mpe2_simple_spread_agent_steps_per_s``: the same loop over MPE2's ``simple_spread_v3.parallel_env(N=3)``
  (discrete actions, ``max_cycles=25``); agent-steps/s.
* ``vmas_navigation_agent_steps_per_s``: VMAS ``navigation`` with 1024 vectorized environments and 4 agents on
  the CPU, continuous random actions for every agent (drawn before the timed loop), no resets (VMAS does not
  reset by itself and random agents rarely finish); agent-steps/s = 1024 · 4 · iterations / elapsed.

``python -m marine_pz.bench --profile [--seconds S]`` prints instead where the time of a step goes: the default
and the 8-agent ParallelEnv under the loop above (the world's step, its observation, the infos, the resets, the
PettingZoo dicts and checks, the loop's own random actions), and a single-learner PPO iteration of the ``fast``
preset (the world, the policy's forward passes, the frame stack, the returns, the update), each part timed
around its call (:func:`profile_split`).

The run is single-threaded: ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS`` are set to 1
(unless already set) before numpy and torch are loaded, and ``torch.set_num_threads(1)`` is called. A peer
that is not installed is reported as ``null``, with a note naming the extra that installs it
(``pip install "marine_pz[bench]"``); a peer installed at a version without the timed environment (MPE2 1.2
renamed ``simple_spread_v3``) is an error naming it, not a ``null``.
"""

from __future__ import annotations

import os
import sys

_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
# numpy may already be loaded here (``python -m marine_pz.bench`` imports the ``marine_pz`` package first);
# then its thread pools were sized without these limits, and :func:`main` restarts the process with them.
_PRELOADED_UNLIMITED = "numpy" in sys.modules and any(var not in os.environ for var in _THREAD_VARS)
for _var in _THREAD_VARS:
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib.metadata  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

__all__ = ["FIGURES", "Figure", "build_figure", "machine_info", "main", "profile_split", "run_figures", "time_steps"]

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


def _set_torch_threads() -> None:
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


def _parallel_stepper(env: Any, seed: int) -> Stepper:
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

    return _parallel_stepper(marine_pz.parallel_env(), seed)


def _marine_multi_stepper(seed: int) -> Stepper:
    """``marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3)``."""
    import marine_pz

    return _parallel_stepper(marine_pz.parallel_env(n_agents=8, n_movers=0, n_static=3), seed)


def _mpe2_stepper(seed: int) -> Stepper:
    """MPE2 ``simple_spread_v3.parallel_env(N=3)`` with its default discrete actions."""
    from mpe2 import simple_spread_v3

    return _parallel_stepper(simple_spread_v3.parallel_env(N=3), seed)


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


class _Timers:
    """Wall-clock time spent inside chosen methods, by label: each method is wrapped while the block runs.

    ``targets`` maps a label to one ``(owner, name)`` method or a list of them; a label in ``within`` counts only
    the calls made while a call of the label it maps to is running (the rollout's forward passes, not the
    update's).
    """

    def __init__(self, targets: dict[str, Any], within: dict[str, str] | None = None) -> None:
        self.targets, self.within = targets, within or {}
        self.spent = dict.fromkeys(targets, 0.0)
        self._running = dict.fromkeys(targets, 0)
        self._saved: list[tuple[Any, str, Any]] = []

    def __enter__(self) -> _Timers:
        for label, methods in self.targets.items():
            for owner, name in methods if isinstance(methods, list) else [methods]:
                original = getattr(owner, name)
                self._saved.append((owner, name, original))
                setattr(owner, name, self._timed(label, original))
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, original in reversed(self._saved):
            setattr(owner, name, original)

    def _timed(self, label: str, func: Callable) -> Callable:
        spent, running, outer = self.spent, self._running, self.within.get(label)

        def timed(*args, **kwargs):
            if outer is not None and not running[outer]:
                return func(*args, **kwargs)
            running[label] += 1
            start = time.perf_counter()
            try:
                return func(*args, **kwargs)
            finally:
                spent[label] += time.perf_counter() - start
                running[label] -= 1

        return timed


def _run_for(step: Callable[[], Any], seconds: float) -> tuple[float, int]:
    """Call ``step`` for about ``seconds`` (at least once); the elapsed time and the number of calls."""
    start, calls = time.perf_counter(), 0
    while time.perf_counter() - start < seconds or not calls:
        step()
        calls += 1
    return time.perf_counter() - start, calls


def profile_split(seconds: float = 3.0, seed: int = 0) -> dict[str, dict[str, float]]:
    """Where the time of a ParallelEnv step and of a PPO iteration goes, in per cent of the whole.

    Returns:
        ``{setup: {part: per cent}}`` plus each setup's ``"total_us"`` per step (or per iteration); printed too.
    """
    import marine_pz
    from marine_pz.envs.parallel import MarineParallelEnv
    from marine_pz.world import World

    out: dict[str, dict[str, float]] = {}
    for name, kwargs in (("default ParallelEnv", {}), ("8-agent ParallelEnv", {"n_agents": 8, "n_movers": 0,
                                                                                "n_static": 3})):  # fmt: skip
        env = marine_pz.parallel_env(**kwargs)
        step = _parallel_stepper(env, seed)
        time_steps(step, min(0.5, seconds / 4))  # warm-up (and the kernels' first load)
        targets = {
            "world step (dynamics, outcomes)": (World, "step"),
            "world observe (grids, classes)": (World, "observe"),
            "infos": (MarineParallelEnv, "_infos"),
            "reset": (MarineParallelEnv, "reset"),
            "ParallelEnv.step": (MarineParallelEnv, "step"),
        }
        with _Timers(targets) as timers:
            total, steps = _run_for(step, seconds)
        spent = timers.spent
        parts = {k: spent[k] for k in ("world step (dynamics, outcomes)", "world observe (grids, classes)", "infos")}
        parts["PettingZoo dicts and checks"] = spent["ParallelEnv.step"] - sum(parts.values())
        parts["reset (world, dicts, infos)"] = spent["reset"]
        parts["the loop (random actions)"] = total - spent["ParallelEnv.step"] - spent["reset"]
        out[name] = {k: 100.0 * v / total for k, v in parts.items()} | {"total_us": 1e6 * total / steps}
    try:
        import torch  # noqa: F401
    except ImportError:
        print('PPO iteration: torch not installed (pip install "marine_pz[train]")', flush=True)
    else:
        out["single-learner PPO iteration (fast preset)"] = _profile_ppo(seconds, seed)
    for name, parts in out.items():
        total = parts.pop("total_us")
        unit = "iteration" if "PPO" in name else "step"
        print(f"{name}: {total:,.0f} µs per {unit}", flush=True)
        for part, share in parts.items():
            print(f"  {share:5.1f} %  {part}", flush=True)
        parts["total_us"] = total
    return out


def _profile_ppo(seconds: float, seed: int) -> dict[str, float]:
    """The split of single-learner PPO iterations of the ``fast`` preset (256 environments × 32 steps)."""
    import dataclasses

    from marine_pz.perception.frame_stack import FrameStack
    from marine_pz.rl import ppo
    from marine_pz.world import World

    learner = ppo.PPO(dataclasses.replace(ppo.PRESETS["fast"], seed=seed))
    learner.iteration()  # warm-up
    model = type(learner.model)
    targets = {
        "world step (dynamics, outcomes, resets)": (World, "step"),
        "world observe (grids, classes)": (World, "observe"),
        "policy and value forward passes": [(model, "logits"), (model, "value")],
        "action sampling": (ppo, "sample_actions"),  # imported by name into the PPO module: timed there
        "frame stack": (FrameStack, "push"),
        "collect": (ppo.PPO, "collect"),
        "returns (GAE)": (ppo.PPO, "advantages"),
        "update (epochs of minibatches)": (ppo.PPO, "update"),
    }
    # The forward passes are counted inside collect only (the update's are the update's).
    with _Timers(targets, within={"policy and value forward passes": "collect"}) as timers:
        total, iterations = _run_for(learner.iteration, seconds)
    spent = timers.spent
    collect_parts = ("world step (dynamics, outcomes, resets)", "world observe (grids, classes)",
                     "policy and value forward passes", "action sampling", "frame stack")  # fmt: skip
    parts = {k: spent[k] for k in collect_parts}
    parts["collect: the rest (tensors, storage)"] = spent["collect"] - sum(parts.values())
    parts["returns (GAE)"] = spent["returns (GAE)"]  # called by the update
    parts["update (epochs of minibatches)"] = spent["update (epochs of minibatches)"] - spent["returns (GAE)"]
    parts["the rest (statistics)"] = total - spent["collect"] - spent["update (epochs of minibatches)"]
    return {k: 100.0 * v / total for k, v in parts.items()} | {"total_us": 1e6 * total / iterations}


def _version(package: str) -> str | None:
    """The installed version of ``package``, None if it is not installed."""
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def machine_info() -> dict[str, Any]:
    """The machine and the software versions the figures were measured on."""
    info: dict[str, Any] = {
        "processor": platform.processor() or platform.machine(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": _version("numba"),
        "threads": {var: os.environ.get(var) for var in _THREAD_VARS},
    }
    try:
        import torch
    except ImportError:
        info["torch"] = None
    else:
        info["torch"] = torch.__version__
        info["torch_threads"] = torch.get_num_threads()
    return info


def _parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m marine_pz.bench",
        description="Single-thread throughput of marine_pz (batched core and PettingZoo env) and of MPE2 and VMAS.",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON line with every figure, last")
    parser.add_argument(
        "--seconds", type=float, default=3.0, help="timed wall-clock seconds per figure, after a warm-up (default 3)"
    )
    parser.add_argument(
        "--only",
        action="append",
        choices=FIGURE_NAMES,
        metavar="NAME",
        help=f"run only this figure (repeatable); one of: {', '.join(FIGURE_NAMES)}",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the environments and actions (default 0)")
    parser.add_argument(
        "--rounds", type=int, default=3, help="interleaved rounds per figure; the best is reported (default 3)"
    )
    parser.add_argument(
        "--profile", action="store_true", help="print where the time of a ParallelEnv step and a PPO iteration goes"
    )
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        parser.error(f"--seconds must be positive, got {args.seconds}")
    if args.rounds < 1:
        parser.error(f"--rounds must be at least 1, got {args.rounds}")
    return args


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run the benchmark and print its lines.

    Args:
        argv: command-line arguments (``sys.argv[1:]`` if None).

    Returns:
        The figures by name (None for a peer not installed), plus ``"machine"``.
    """
    args = _parse_args(argv)
    _set_torch_threads()
    machine = machine_info()
    print(
        f"machine: {machine['processor']}, {machine['cpu_count']} CPUs, {machine['platform']}; "
        f"python {machine['python']}, numpy {machine['numpy']}, numba {machine['numba']}, torch {machine['torch']}; "
        f"one thread (OMP_NUM_THREADS={machine['threads']['OMP_NUM_THREADS']})",
        flush=True,
    )
    if args.profile:
        return {"profile": profile_split(args.seconds, args.seed), "machine": machine}
    selected = [f for f in FIGURES if args.only is None or f.name in args.only]
    results: dict[str, Any] = dict(run_figures(selected, args.seconds, args.rounds, args.seed))
    results["machine"] = machine
    if args.json:
        print(json.dumps(results), flush=True)
    return results


def _restart_with_thread_limits() -> None:
    """Re-run this command in a fresh process when numpy was loaded before the thread limits were set."""
    if _PRELOADED_UNLIMITED:
        sys.stdout.flush()
        os.execv(sys.executable, [sys.executable, "-m", "marine_pz.bench", *sys.argv[1:]])


if __name__ == "__main__":
    _restart_with_thread_limits()
    main()
