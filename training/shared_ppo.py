"""Train one policy shared by every ship: 4 learning agents and 3 static obstacles (COLREG-aware traffic).

    python training/shared_ppo.py                        # the `fast` shared preset (4 agents, 3 static)
    python training/shared_ppo.py --no-colregs           # the ablation: the same run without the COLREG encoding
    python training/shared_ppo.py --n-agents 8 --n-movers 2   # more learners, random movers mixed in
    python training/shared_ppo.py --resume runs/shared/latest.pt
    python training/shared_ppo.py --help                 # every field of the config, with its meaning

Parameter sharing: every agent of every environment is a row of one PPO (each live agent-step is one sample
of one policy); a ship that ends leaves its environment, which restarts when its last agent is done. The
periodic evaluation plays the training world itself (500 episodes from the fixed evaluation seed) and logs
the COLREG compliance beside the outcome rates. Progress bar, ``progress.csv``, TensorBoard events and
checkpoints in ``--out`` as for ``single_agent.py``.
"""

from __future__ import annotations

from pathlib import Path

from marine_pz.eval.periodic import periodic_evaluation
from marine_pz.rl.cli import parse_config
from marine_pz.rl.config import SHARED_PRESETS
from marine_pz.rl.train import print_config, train


def main(argv: list[str] | None = None) -> Path:
    cfg, preset = parse_config(SHARED_PRESETS, "fast", __doc__.splitlines()[0], argv)
    if cfg.n_agents < 2:
        raise SystemExit("shared_ppo.py trains several agents (--n-agents >= 2); use training/single_agent.py")
    if cfg.eval_density != SHARED_PRESETS[preset].eval_density:
        raise SystemExit(
            "--eval-density is single_agent.py's: the shared trainer's periodic evaluation plays its training world"
        )
    print_config(cfg, preset)
    return train(cfg, evaluate=periodic_evaluation(cfg, shared=True))


if __name__ == "__main__":
    main()
