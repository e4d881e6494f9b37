"""The PPO run's config (SPEC §8): the world it trains in, the algorithm, the network and the run, with the
presets of both trainers (:data:`PRESETS`, :data:`SHARED_PRESETS`); the PPO itself is :mod:`marine_pz.rl.ppo`.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Annotated, Any

from marine_pz.core.config import EnvConfig

__all__ = ["PRESETS", "SHARED_PRESETS", "PPOConfig", "env_config_of"]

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
