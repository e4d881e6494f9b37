"""``python -m marine_pz.bench --profile``: where the time of a ParallelEnv step and of a PPO iteration goes."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from marine_pz.bench.throughput import parallel_stepper, time_steps

__all__ = ["profile_split"]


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
        step = parallel_stepper(env, seed)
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
