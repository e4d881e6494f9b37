"""Proximal Policy Optimisation on the batched core (paper §5.1, Table 2; SPEC §8).

One implementation for every trainer: a *row* is one ship of one environment, so the paper's single learner
(E environments × 1 agent) and the parameter-shared fleet (E environments × A agents, one policy) are the same
loop over ``R = E·A`` rows. Storage is preallocated ``(T, R, ...)`` as in CleanRL's ``ppo.py``; advantages are
GAE(λ) (λ = 1 gives the paper's Monte-Carlo returns against the value baseline); the update is the clipped
surrogate with a value loss and an entropy bonus.

A sample is only stored for a row whose ship is in the world: with ``auto_reset="env"`` a finished agent of a
multi-agent environment waits for the others, and its rows are masked out (``valid``) until the environment
restarts; with ``auto_reset="ship"`` a finished ship is replaced at once and every row is always valid.
Episode ends (goal, collisions, timeout) are terminal: the paper gives the timeout a reward of 0 and no
bootstrap.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn

from marine_pz.perception.frame_stack import FrameStack
from marine_pz.rl.checkpoint import CheckpointError, load_checkpoint
from marine_pz.rl.config import PRESETS, SHARED_PRESETS, PPOConfig, env_config_of
from marine_pz.rl.networks import ActorCritic, masked_logits, sample_actions
from marine_pz.rl.policy import PolicyMovers
from marine_pz.world import OUTCOME_NAMES, World

__all__ = ["PPO", "PRESETS", "SHARED_PRESETS", "PPOConfig", "env_config_of"]

N_ACTIONS = 5
"""The ``Discrete(5)`` actions of every ship (``marine_pz.core.dynamics.ACTION_NAMES``)."""


def native_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 natively (AMX or AVX512-BF16), where ``precision="bfloat16"`` pays."""
    checks = (getattr(torch.cpu, name, None) for name in ("_is_amx_tile_supported", "_is_avx512_bf16_supported"))
    return any(check() for check in checks if check is not None)


@dataclass
class Counters:
    """Progress of a run, saved in checkpoints."""

    global_step: int = 0
    updates: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    """Seconds of wall-clock time of the run so far (training, evaluation, logging; across resumes)."""
    outcomes: list[int] = field(default_factory=lambda: [0] * len(OUTCOME_NAMES))


class PPO:
    """A PPO learner over the rows of one batched world.

    Args:
        cfg: the run's config; with ``mover_policy`` set, that checkpoint drives the world's movers.
    """

    def __init__(self, cfg: PPOConfig) -> None:
        self.cfg = cfg
        torch.set_num_threads(cfg.torch_threads)
        if cfg.precision == "bfloat16" and not native_bfloat16():
            warnings.warn(
                "precision='bfloat16' on a CPU without AMX or AVX512-BF16: its bfloat16 arithmetic is emulated and "
                "slower than float32; pass --precision float32",
                stacklevel=2,
            )
        self.env_config = env_config_of(cfg)
        self.movers = PolicyMovers(cfg.mover_policy) if cfg.mover_policy is not None else None
        self.world = World(
            self.env_config, cfg.n_envs, rng=np.random.default_rng([cfg.seed, 0]), auto_reset=cfg.auto_reset,
            traffic=self.movers,
        )  # fmt: skip
        self.obs_dim = self.world.layout.n_cells
        self.rows = cfg.n_envs * cfg.n_agents
        torch.manual_seed(cfg.seed)
        self.model = ActorCritic(self.obs_dim * cfg.frame_stack, N_ACTIONS, cfg.hidden, cfg.activation)
        if cfg.init_from is not None and cfg.resume is None:  # a resumed run restores its own weights
            self._load_weights(cfg.init_from)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=cfg.learning_rate, eps=cfg.adam_eps)
        self.generator = torch.Generator().manual_seed(cfg.seed)
        self.stack = FrameStack(self.rows, self.obs_dim, cfg.frame_stack)
        self.counters = Counters()
        T, R, D = cfg.rollout_steps, self.rows, self.obs_dim * cfg.frame_stack
        # The stacked grids. At bfloat16 they are stored as bfloat16: the networks' first layers, their only
        # reader, round their input to bfloat16 under autocast anyway, so this is exact and halves the
        # update's memory traffic (its minibatch gathers and casts cost as much as the 2 x 128 network).
        obs_dtype = torch.bfloat16 if cfg.precision == "bfloat16" else torch.float32
        self.obs = torch.zeros((T, R, D), dtype=obs_dtype)
        self.actions = torch.zeros((T, R), dtype=torch.long)
        self.logprobs = torch.zeros((T, R))
        self.rewards = torch.zeros((T, R))
        self.dones = torch.zeros((T, R))  # the row's episode ended at this step
        self.values = torch.zeros((T, R))
        self.valid = torch.zeros((T, R), dtype=torch.bool)  # the row's ship was in the world
        # The shield's masks of the actions (SPEC §11; all admitted without a shield): invalid-action masking in
        # the sampling, the log-probabilities and the entropy, so that the action taken is the one executed.
        self.shielded = self.world.shield != "off"
        self.masks = torch.ones((T, R, N_ACTIONS), dtype=torch.bool)
        self.world.reset()  # (and its traffic, the movers)
        self.next_obs = torch.from_numpy(self.stack.push(self.world.observe().reshape(R, -1)).copy())
        self.recent: list[tuple[int, int]] = []  # (outcome code, length) of episodes since the last log
        self.recent_violations = 0  # COLREG violations penalised since the last log

    def _load_weights(self, path: str) -> None:
        """The network weights of checkpoint ``path`` (for ``init_from``)."""
        state = load_checkpoint(path)
        spec = state["policy"]
        mine = {"obs_dim": self.obs_dim, "frame_stack": self.cfg.frame_stack, "hidden": list(self.cfg.hidden),
                "activation": self.cfg.activation, "n_actions": N_ACTIONS}  # fmt: skip
        differ = {k: (spec.get(k), v) for k, v in mine.items() if spec.get(k) != v}
        if differ:
            raise CheckpointError(f"init_from {path}: its network differs from this run's (checkpoint, run): {differ}")
        self.model.load_state_dict(state["model"])

    def _precision(self) -> torch.autocast:
        """The autocast context of the network's passes (a no-op at float32)."""
        return torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.cfg.precision == "bfloat16")

    # ------------------------------------------------------------------ rollouts
    def collect(self) -> None:
        """Fill the storage with ``rollout_steps`` steps of every row."""
        cfg, world, R = self.cfg, self.world, self.rows
        E, A = cfg.n_envs, cfg.n_agents
        for t in range(cfg.rollout_steps):
            self.obs[t] = self.next_obs
            alive = torch.from_numpy(world.alive.reshape(R).copy())
            with torch.no_grad(), self._precision():
                logits = self.model.logits(self.next_obs).float()
                self.values[t] = self.model.value(self.next_obs)
            if self.shielded:
                self.masks[t] = torch.from_numpy(world.action_mask.reshape(R, N_ACTIONS))
                logits = masked_logits(logits, self.masks[t])
            action = sample_actions(logits, self.generator)
            self.logprobs[t] = torch.log_softmax(logits, -1).gather(1, action[:, None]).squeeze(1)
            self.actions[t] = action
            self.valid[t] = alive
            result = world.step(action.numpy().reshape(E, A))  # the world asks its traffic for the movers' actions
            ended = (result.terminated | result.truncated).reshape(R)
            self.rewards[t] = torch.from_numpy(result.reward.reshape(R))
            self.dones[t] = torch.from_numpy((ended | ~alive.numpy()).astype(np.float32))
            if result.colreg_violations is not None:
                self.recent_violations += int(result.colreg_violations.sum())
            if ended.any():
                codes, lengths = result.outcome.reshape(R)[ended], result.steps.reshape(R)[ended]
                self.recent.extend(zip(codes.tolist(), lengths.tolist(), strict=True))
                # Every row of a restarted environment starts a new stack, those of ships that finished
                # earlier included (their stacks hold their final grid).
                self.stack.reset(ended | np.repeat(result.env_done, A))
            grids = world.observe().reshape(R, -1)
            self.next_obs = torch.from_numpy(self.stack.push(grids).copy())
            self.counters.global_step += int(alive.sum())
        for code, _ in self.recent:
            self.counters.outcomes[code] += 1
        self.counters.episodes += len(self.recent)

    def advantages(self) -> tuple[torch.Tensor, torch.Tensor]:
        """GAE(λ) advantages and returns, ``(T, R)`` each; invalid samples get 0 and cut the recursion."""
        cfg = self.cfg
        with torch.no_grad(), self._precision():
            next_value = self.model.value(self.next_obs).float()
        adv = torch.zeros_like(self.rewards)
        last = torch.zeros(self.rows)
        for t in reversed(range(cfg.rollout_steps)):
            nonterminal = 1.0 - self.dones[t]
            following = next_value if t == cfg.rollout_steps - 1 else self.values[t + 1]
            delta = self.rewards[t] + cfg.gamma * following * nonterminal - self.values[t]
            last = delta + cfg.gamma * cfg.gae_lambda * nonterminal * last
            last = torch.where(self.valid[t], last, torch.zeros_like(last))
            adv[t] = last
        return adv, adv + self.values

    # ------------------------------------------------------------------ the update
    def update(self) -> dict[str, float]:
        """One PPO update on the stored batch; returns the mean losses and diagnostics."""
        cfg = self.cfg
        keep = self.valid.reshape(-1)
        if cfg.anneal_lr:
            # By samples, not updates: with several agents per environment an update holds only the ships at
            # sea, fewer than batch_size samples, so the number of updates of a run is not known in advance.
            # The fraction left before this batch was collected: the first update runs at the full rate and
            # the last one above 0 (CleanRL's schedule, counted in agent-steps).
            before = self.counters.global_step - int(keep.sum())
            frac = max(0.0, 1.0 - before / cfg.total_steps)
            for group in self.optimizer.param_groups:
                group["lr"] = frac * cfg.learning_rate
        adv, ret = self.advantages()
        b_obs = self.obs.reshape(-1, self.obs.shape[-1])[keep]
        b_mask = self.masks.reshape(-1, N_ACTIONS)[keep] if self.shielded else None
        b_act, b_logp = self.actions.reshape(-1)[keep], self.logprobs.reshape(-1)[keep]
        b_adv, b_ret, b_val = adv.reshape(-1)[keep], ret.reshape(-1)[keep], self.values.reshape(-1)[keep]
        n = b_obs.shape[0]
        mb = max(1, n // cfg.n_minibatches)
        stats = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0, "approx_kl": 0.0, "clip_frac": 0.0}
        count = 0
        for _ in range(cfg.update_epochs):
            order = torch.randperm(n, generator=self.generator)
            for start in range(0, n - mb + 1, mb):
                idx = order[start : start + mb]
                x = b_obs[idx]
                with self._precision():
                    logits = self.model.logits(x).float()
                    value = self.model.value(x).float()
                if b_mask is not None:
                    logits = masked_logits(logits, b_mask[idx])
                logp_all = torch.log_softmax(logits, -1)
                logp = logp_all.gather(1, b_act[idx, None]).squeeze(1)
                entropy = -(logp_all.exp() * logp_all).sum(-1).mean()
                log_ratio = logp - b_logp[idx]
                ratio = log_ratio.exp()
                a = b_adv[idx]
                if cfg.norm_adv and len(a) > 1:  # one sample has no spread (its std is NaN)
                    a = (a - a.mean()) / (a.std() + 1e-8)
                policy_loss = torch.max(-a * ratio, -a * ratio.clamp(1 - cfg.clip_coef, 1 + cfg.clip_coef)).mean()
                value_loss = 0.5 * (value - b_ret[idx]).pow(2).mean()
                loss = policy_loss + cfg.vf_coef * value_loss - cfg.ent_coef * entropy
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
                self.optimizer.step()
                with torch.no_grad():
                    stats["policy_loss"] += policy_loss.item()
                    stats["value_loss"] += value_loss.item()
                    stats["entropy"] += entropy.item()
                    stats["approx_kl"] += ((ratio - 1) - log_ratio).mean().item()
                    stats["clip_frac"] += ((ratio - 1).abs() > cfg.clip_coef).float().mean().item()
                count += 1
        self.counters.updates += 1
        stats = {k: v / max(count, 1) for k, v in stats.items()}
        var = b_ret.var() if n > 1 else torch.tensor(0.0)
        stats["explained_variance"] = float(1 - (b_ret - b_val).var() / var) if var > 0 else float("nan")
        stats["learning_rate"] = self.optimizer.param_groups[0]["lr"]
        return stats

    def iteration(self) -> dict[str, float]:
        """Collect one batch and update on it; returns the update's stats and the episodes' outcome rates."""
        self.collect()
        stats = self.update()
        stats.update(self.episode_stats())
        return stats

    def episode_stats(self) -> dict[str, float]:
        """Outcome rates (%) and mean length of the episodes finished since the last call."""
        recent, self.recent = self.recent, []
        violations, self.recent_violations = self.recent_violations, 0
        n = len(recent)
        out: dict[str, float] = {"episodes_in_batch": float(n)}
        shaped = self.env_config.episode.colreg_penalty > 0 and n
        out["colreg_violations"] = violations / n if shaped else float("nan")
        codes = np.array([c for c, _ in recent], dtype=int)
        for code, name in enumerate(OUTCOME_NAMES):
            if name is not None:
                out[f"{name}_rate"] = 100.0 * float((codes == code).mean()) if n else float("nan")
        out["episode_length"] = float(np.mean([length for _, length in recent])) if n else float("nan")
        return out

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run exactly, as torch-loadable (weights-only) data."""
        world = {
            k: (torch.from_numpy(v) if isinstance(v, np.ndarray) else v) for k, v in self.world.get_state().items()
        }
        return {
            "format": "marine_pz.ppo",
            "version": 1,
            "config": dataclasses.asdict(self.cfg),
            "env_config": self.env_config.to_flat(),
            "policy": {
                "obs_dim": self.obs_dim,
                "frame_stack": self.cfg.frame_stack,
                "hidden": list(self.cfg.hidden),
                "activation": self.cfg.activation,
                "n_actions": N_ACTIONS,
            },
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "torch_generator": self.generator.get_state(),
            "torch_rng": torch.get_rng_state(),
            "world": world,
            "frame_stack_buffer": torch.from_numpy(self.stack.buffer.copy()),
            "next_obs": self.next_obs.clone(),
            "counters": dataclasses.asdict(self.counters),
            **({} if self.movers is None else {
                f"mover_{k}": torch.from_numpy(v) for k, v in self.movers.state_dict().items()
            }),
        }  # fmt: skip

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Continue from a :meth:`state_dict` (the config must describe the same world and network).

        Raises:
            CheckpointError: the state lacks part of a training state (a file holding only a policy, or cut
                short), named; or its world state does not fit this run's world.
        """
        needed = ["model", "optimizer", "torch_generator", "torch_rng", "world", "frame_stack_buffer", "next_obs",
                  "counters"]  # fmt: skip
        if self.movers is not None:
            needed += ["mover_stack_buffer", "mover_episode"]
        missing = [k for k in needed if k not in state]
        if missing:
            raise CheckpointError(f"the checkpoint cannot be resumed: it lacks {missing}")
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        # The optimiser's state brings back the hyperparameters it was saved with; this run's config decides
        # them (the same values when nothing was changed, so the run continues exactly).
        for group in self.optimizer.param_groups:
            group["eps"] = self.cfg.adam_eps
            if not self.cfg.anneal_lr:  # annealed, the rate is set from the schedule before every update
                group["lr"] = self.cfg.learning_rate
        self.generator.set_state(state["torch_generator"])
        torch.set_rng_state(state["torch_rng"])
        world = {k: (v.numpy() if isinstance(v, torch.Tensor) else v) for k, v in state["world"].items()}
        try:
            self.world.set_state(world)
        except ValueError as err:
            raise CheckpointError(f"the checkpoint cannot be resumed: {err}") from err
        self.world.observe()  # refresh the COLREG classes of the restored state
        self.stack.buffer[:] = state["frame_stack_buffer"].numpy()
        self.next_obs = state["next_obs"].clone()
        self.counters = Counters(**state["counters"])
        if self.movers is not None:
            self.movers.load_state_dict({k: state[f"mover_{k}"].numpy() for k in ("stack_buffer", "episode")})
