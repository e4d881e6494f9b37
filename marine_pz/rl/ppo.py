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
import functools
import warnings
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
import torch
from torch import nn

from marine_pz.core.config import EnvConfig
from marine_pz.perception.frame_stack import FrameStack
from marine_pz.rl.checkpoint import CheckpointError, load_checkpoint
from marine_pz.rl.networks import ActorCritic, sample_actions
from marine_pz.rl.policy import PolicyMovers
from marine_pz.world import OUTCOME_NAMES, World

__all__ = ["PPO", "PRESETS", "SHARED_PRESETS", "PPOConfig", "env_config_of"]

N_ACTIONS = 5
_LEGACY_ENV_FIELDS = ("n_agents", "n_movers", "n_static", "colregs", "colreg_reading", "colreg_penalty")
"""World fields of PPO configs saved before ``env``: :meth:`PPOConfig.from_dict` moves them into it."""
try:  # the trainers' CLI (tyro) sets env through their own flags, not field by field
    from tyro.conf import Suppress

    _EnvOverrides = Annotated[dict[str, Any], Suppress]
except ImportError:  # tyro is the train extra's; the learning layer works without it
    _EnvOverrides = dict[str, Any]


@dataclass(frozen=True)
class PPOConfig:
    """Everything a PPO run depends on: the world it trains in, the algorithm, the network and the run."""

    # --- the world
    density: int = 3
    """Paper density k: k static obstacles and k random movers, unless env says otherwise."""
    env: _EnvOverrides = field(default_factory=dict)
    """Overrides of the environment's config, by flat field (``EnvConfig.from_flat``) over the density's world:
    e.g. {"n_agents": 4, "n_movers": 0, "colreg_penalty": 3.0}. The trainers set it with --n-agents, --n-movers,
    --n-static, --colregs/--no-colregs, --colreg-reading, --colreg-penalty and --env FIELD=VALUE."""
    auto_reset: str = "env"
    """How finished ships are replaced during training: "env" (restart an environment when all its agents are
    done) or "ship" (respawn each finished ship at once)."""
    mover_policy: str | None = None
    """Checkpoint driving the movers (COLREG-aware traffic); None: random movers."""

    # --- rollouts
    n_envs: int = 256
    """Environments stepped together."""
    rollout_steps: int = 32
    """Steps per environment between updates; the batch is n_envs · n_agents · rollout_steps samples."""
    total_steps: int = 15_000_000
    """Agent-steps to train for."""

    # --- the algorithm
    learning_rate: float = 1e-3
    """Adam learning rate."""
    anneal_lr: bool = True
    """Decay the learning rate linearly to 0 over total_steps (by agent-steps collected)."""
    adam_eps: float = 1e-5
    """Adam epsilon."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE λ (1.0: Monte-Carlo returns, as the paper, bootstrapped from the value where a rollout cuts an episode)."""
    n_minibatches: int = 4
    """Minibatches per epoch."""
    update_epochs: int = 4
    """Passes over each batch."""
    clip_coef: float = 0.2
    """PPO clipping ε."""
    ent_coef: float = 0.01
    """Entropy coefficient c2."""
    vf_coef: float = 0.5
    """Value-loss coefficient c1."""
    max_grad_norm: float = 0.5
    """Gradient-norm clip."""
    norm_adv: bool = True
    """Normalise advantages per minibatch."""

    # --- the network
    hidden: tuple[int, ...] = (128, 128)
    """Hidden layer sizes of the actor and of the critic (separate networks)."""
    activation: str = "tanh"
    """Hidden activation: tanh or relu."""
    frame_stack: int = 4
    """Grids stacked as the network input (4: 832 values)."""
    precision: str = "float32"
    """Arithmetic of the network's forward and backward passes in rollouts and updates: "float32", or
    "bfloat16" (torch CPU autocast; weights, optimiser and returns stay float32, and a loaded policy acts in
    float32). bfloat16 is faster only on CPUs with AMX or AVX512-BF16 (a 2-core x86_64 VM with AMX: 1.3x per iteration
    on 2 x 128, 1.5x on 2 x 256), slower elsewhere."""

    # --- the run
    seed: int = 1
    """Training seed (training worlds draw from [seed, 0]; evaluations from their own fixed seed)."""
    torch_threads: int = 2
    """Torch intra-op threads."""
    out: str = "runs/single_agent"
    """Output folder: CSV log, TensorBoard events, checkpoints."""
    resume: str | None = None
    """Checkpoint to resume from (exactly: model, optimiser, RNGs, world and counters)."""
    init_from: str | None = None
    """Start a new run from this checkpoint's network weights (fine-tuning: a fresh optimiser, worlds and
    counters, so total_steps is the fine-tuning budget); the network sizes must match."""
    checkpoint_every_s: float = 180.0
    """Wall-clock seconds between checkpoints (also written at the end and on Ctrl-C)."""
    eval_every_s: float = 180.0
    """Wall-clock seconds between deterministic evaluations (0: never)."""
    eval_episodes: int = 500
    """Episodes per periodic evaluation."""
    eval_density: int = 3
    """Density of the periodic evaluation (single_agent.py; the shared trainer evaluates in its training world)."""
    progress: bool = True
    """Show a progress bar."""

    def __post_init__(self) -> None:
        ints = ("density", "n_envs", "rollout_steps", "total_steps", "n_minibatches", "update_epochs",
                "frame_stack", "torch_threads", "eval_episodes")  # fmt: skip
        for name in ints:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (0 if name == "density" else 1):
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.env, dict) or not all(isinstance(k, str) for k in self.env):
            raise ValueError(f"env must be a dict of environment config fields, got {self.env!r}")
        object.__setattr__(self, "env", dict(self.env))
        self.env_config  # noqa: B018  (an unknown field raises TypeError, a bad value ValueError, named)
        for name in ("learning_rate", "adam_eps", "clip_coef", "max_grad_norm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("gamma", "gae_lambda"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.auto_reset not in ("env", "ship"):
            raise ValueError(f"auto_reset must be 'env' or 'ship', got {self.auto_reset!r}")
        if not self.hidden or any(not isinstance(h, int) or h < 1 for h in self.hidden):
            raise ValueError(f"hidden must be positive layer sizes, got {self.hidden!r}")
        if self.activation not in ("tanh", "relu"):
            raise ValueError(f"activation must be 'tanh' or 'relu', got {self.activation!r}")
        if self.precision not in ("float32", "bfloat16"):
            raise ValueError(f"precision must be 'float32' or 'bfloat16', got {self.precision!r}")
        if self.batch_size < 2 * self.n_minibatches:
            raise ValueError(
                f"the batch ({self.batch_size} samples) must hold at least 2 per minibatch "
                f"(n_minibatches {self.n_minibatches})"
            )

    @property
    def batch_size(self) -> int:
        """Samples per update."""
        return self.n_envs * self.n_agents * self.rollout_steps

    @functools.cached_property
    def env_config(self) -> EnvConfig:
        """The environment config this run trains in (:func:`env_config_of`)."""
        return env_config_of(self)

    @property
    def n_agents(self) -> int:
        """Learning ships per environment (the environment config's)."""
        return self.env_config.world.n_agents

    @classmethod
    def from_dict(cls, saved: dict[str, Any]) -> PPOConfig:
        """The config of a checkpoint's ``config`` dict; the world fields of configs saved before ``env`` existed
        (``n_agents``, ``n_movers``, ``n_static``, ``colregs``, ``colreg_reading``, ``colreg_penalty``) become
        its overrides.

        Raises:
            ValueError: naming fields this marine_pz does not know.
        """
        saved = dict(saved)
        env = dict(saved.pop("env", {}))
        for name in _LEGACY_ENV_FIELDS:
            if name in saved:
                value = saved.pop(name)
                if value is not None:
                    env.setdefault(name, value)
        if "hidden" in saved:
            saved["hidden"] = tuple(saved["hidden"])
        unknown = sorted(set(saved) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise ValueError(f"config fields this marine_pz lacks: {unknown}")
        return cls(**saved, env=env)


def env_config_of(cfg: PPOConfig, density: int | None = None) -> EnvConfig:
    """The environment config a PPO config trains in: the density's world (k static obstacles, k random movers)
    with the config's ``env`` overrides; at another ``density`` (an evaluation), that density's counts win."""
    k = cfg.density if density is None else density
    fields: dict[str, Any] = {"n_movers": k, "n_static": k, **cfg.env}
    if density is not None:
        fields.update(n_movers=k, n_static=k)
    if cfg.mover_policy is not None:
        fields["mover_behavior"] = "policy"
    return EnvConfig.from_flat(**fields)


PRESETS: dict[str, PPOConfig] = {
    # The paper, SPEC §8: separate actor and critic of 3 × 512, Adam 1e-4 (betas 0.9, 0.999), γ 0.99,
    # ε 0.1, batches of 30,000 steps (100 environments × 300 steps) in 10 minibatches, c1 0.5, c2 0.01,
    # Monte-Carlo returns (λ = 1; bootstrapped from V only where a rollout cuts an episode). Left open by the
    # paper and chosen here: tanh activations with orthogonal initialisation, 4 epochs per update, advantages
    # A = G - V(s) normalised per minibatch, gradient norm clipped at 0.5, constant learning rate, 10⁶
    # episodes ≈ 6·10⁷ agent-steps at the paper's 55 steps.
    "paper": PPOConfig(
        n_envs=100,
        rollout_steps=300,
        total_steps=60_000_000,
        learning_rate=1e-4,
        anneal_lr=False,
        adam_eps=1e-8,
        gamma=0.99,
        gae_lambda=1.0,
        n_minibatches=10,
        update_epochs=4,
        clip_coef=0.1,
        ent_coef=0.01,
        vf_coef=0.5,
        hidden=(512, 512, 512),
        activation="tanh",
        out="runs/paper",
    ),
    # Tuned for a 2-core CPU (see the README for the measurements behind it): two hidden layers of 128
    # cost about 20x less per sample than the paper's 3 × 512 (the PPO update, not the simulator, is the
    # bottleneck on a CPU); GAE(0.95) lowers the variance of the returns; 256 environments × 32 steps give
    # 8,192-sample batches, so the policy improves about twice a second; a learning rate of 1e-3 (the KL per
    # update stays below 0.01), annealed to 0 over 30 M agent-steps (about 30 minutes); bfloat16 passes, 1.3x
    # faster per iteration on AMX cores (a 2-core x86_64 VM) (pass --precision float32 on a CPU without them).
    "fast": PPOConfig(total_steps=30_000_000, precision="bfloat16"),
}

SHARED_PRESETS: dict[str, PPOConfig] = {
    # Every ship a learner (training/shared_ppo.py): 4 agents and 3 static obstacles in the 350 m arena, the
    # paper's density 3 with the random movers replaced by learners. The algorithm is the single-learner
    # `fast` preset with the shipped single learner's network and pace: 2 × 256 hidden units at 5e-4, bfloat16
    # passes, 512 environments (the simulator costs per call, so more environments per step are cheaper per
    # agent-step). 512 environments × 4 agents × 16 steps are 32,768 rows per update (of which the ships
    # still at sea are the samples) in 8 minibatches of 4,096, the shipped single learner's minibatch; 55 M
    # agent-steps (the shipped shared policy's budget) take about 2 h here beside a second run. An
    # environment restarts when its last agent is done (auto_reset="env"): training then sees exactly the
    # situations the evaluation plays (every ship starts together, the traffic thins out as ships arrive),
    # and every episode draws new static obstacles; the finished ships' rows cost one forward pass each and
    # are masked out of the update.
    "fast": dataclasses.replace(
        PRESETS["fast"],
        env={"n_agents": 4, "n_movers": 0, "n_static": 3},
        n_envs=512,
        rollout_steps=16,
        n_minibatches=8,
        hidden=(256, 256),
        learning_rate=5e-4,
        total_steps=55_000_000,
        precision="bfloat16",
        out="runs/shared",
    ),
    # The paper's learner (SPEC §8) on the shared world: 100 environments × 4 agents × 75 steps ≈ 30,000 rows.
    "paper": dataclasses.replace(
        PRESETS["paper"], env={"n_agents": 4, "n_movers": 0, "n_static": 3}, rollout_steps=75, out="runs/shared_paper"
    ),
}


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
