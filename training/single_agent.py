"""Train the paper's single learner: one PPO agent among random movers and static obstacles (density 3).

    python training/single_agent.py                      # the `fast` preset, tuned for a 2-core CPU
    python training/single_agent.py --preset paper       # SPEC §8 exactly
    python training/single_agent.py --resume runs/single_agent/latest.pt
    python training/single_agent.py --help               # every field of the config, with its meaning

Progress bar, ``progress.csv`` and TensorBoard events (``tensorboard --logdir runs``) in ``--out``;
checkpoints every few minutes, at the end and on Ctrl-C.
"""

from __future__ import annotations

from pathlib import Path

from marine_pz.eval.periodic import periodic_evaluation
from marine_pz.rl.cli import parse_config
from marine_pz.rl.config import PRESETS
from marine_pz.rl.train import print_config, train


def main(argv: list[str] | None = None) -> Path:
    cfg, preset = parse_config(PRESETS, "fast", __doc__.splitlines()[0], argv)
    if cfg.n_agents != 1:
        raise SystemExit("single_agent.py trains one learner; use training/shared_ppo.py for several agents")
    print_config(cfg, preset)
    return train(cfg, evaluate=periodic_evaluation(cfg, shared=False))


if __name__ == "__main__":
    main()
