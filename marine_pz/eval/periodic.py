"""The trainers' periodic evaluation: the current policy played greedily with the paper's protocol.

:func:`periodic_evaluation` builds the callback :func:`marine_pz.rl.train.train` calls every
``eval_every_s`` seconds; the learning layer (torch) is imported only when an evaluation runs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from marine_pz.eval.protocol import EVAL_SEED, PolicyController, judge_records, run_episodes, summarize
from marine_pz.rules import compliance_summary

if TYPE_CHECKING:
    from marine_pz.rl.ppo import PPO, PPOConfig

__all__ = ["evaluate_now", "periodic_evaluation"]


def evaluate_now(ppo: PPO, density: int | None, episodes: int, compliance: bool = False) -> dict[str, float]:
    """A deterministic evaluation of the current policy (the paper's protocol).

    Args:
        ppo: the learner.
        density: play at this paper density (k static obstacles, k random movers), or in the training world
            itself when None (the shared trainer).
        episodes: environments, one episode each.
        compliance: also judge the COLREG compliance of the agents' encounters (``colreg_compliance``).

    Returns:
        The figures of :func:`marine_pz.eval.summarize` (and ``colreg_compliance`` with ``compliance``).
    """
    from marine_pz.rl.policy import Policy, PolicyMovers
    from marine_pz.rl.ppo import env_config_of

    policy = Policy(ppo.model, ppo.obs_dim, ppo.cfg.frame_stack, deterministic=True)
    config = env_config_of(ppo.cfg, density)
    movers = PolicyMovers(ppo.movers.policy) if ppo.movers is not None else None
    records = run_episodes(config, PolicyController(policy), episodes, EVAL_SEED, record=compliance, movers=movers)
    ppo.model.train()
    row = summarize(records.outcome, records.steps)
    if compliance:
        row["colreg_compliance"] = compliance_summary(judge_records(records, config))["colreg_compliance"]
    return row


def periodic_evaluation(cfg: PPOConfig, shared: bool) -> Callable[[PPO], dict[str, float]]:
    """The periodic evaluation of a trainer, for :func:`marine_pz.rl.train.train`.

    Args:
        cfg: the run's config (``eval_episodes``; ``eval_density`` for the single learner).
        shared: the shared trainer's (``training/shared_ppo.py``): its training world itself, with the COLREG
            compliance; else the single learner's (``training/single_agent.py``): ``cfg.eval_density``.

    Returns:
        The callback: the learner in, its figures out.
    """
    if shared:
        return lambda ppo: evaluate_now(ppo, None, cfg.eval_episodes, compliance=True)
    return lambda ppo: evaluate_now(ppo, cfg.eval_density, cfg.eval_episodes)
