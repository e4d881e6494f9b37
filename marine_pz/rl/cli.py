"""The trainers' command line: a preset, every :class:`PPOConfig` field as a flag, and the environment's flags.

tyro (the train extra) is imported only when :func:`parse_config` runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from marine_pz.core.overrides import parse_overrides
from marine_pz.rl.ppo import PPOConfig
from marine_pz.rl.train import config_from_checkpoint

__all__ = ["ENV_FLAGS", "parse_config"]

ENV_FLAGS = (
    ("--n-agents", "n_agents", int, "Learning ships per environment (1: the paper's single learner)."),
    ("--n-movers", "n_movers", int, "Random movers per environment (default: the density)."),
    ("--n-static", "n_static", int, "Static obstacles per environment (default: the density)."),
    ("--colreg-reading", "colreg_reading", str, 'The classes the grid encodes: "paper" (SPEC §6) or "rules" (the '
     "COLREG judge's roles of SPEC §10 while at risk of collision)."),
    ("--colreg-penalty", "colreg_penalty", float, "COLREG reward shaping: reward -colreg_penalty for each violation "
     "the judge (SPEC §10) charges, at the step it becomes certain; 0: the paper's reward."),
    ("--shield", "shield", str, 'The Rules\' shield (SPEC §11): "off" (the paper), "mask" (the policy learns with '
     'the masks of the duties) or "enforce" (the shield replaces actions outside them); masked PPO either way.'),
)  # fmt: skip
"""The trainers' flags for the environment overrides (``PPOConfig.env``): flag, field, type, help."""


def _env_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(add_help=False)
    for flag, name, kind, text in ENV_FLAGS:
        parser.add_argument(flag, dest=name, type=kind, default=None, help=text, metavar=kind.__name__.upper())
    parser.add_argument("--colregs", dest="colregs", action="store_true", default=None,
                        help="Encode the COLREGs in the grid (the default).")  # fmt: skip
    parser.add_argument("--no-colregs", dest="colregs", action="store_false", help="Do not encode them.")
    parser.add_argument(
        "--env",
        dest="env",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="Any other environment config field (repeatable), e.g. --env fair_start=always.",
    )
    return parser


def parse_config(
    presets: dict[str, PPOConfig], default: str, description: str, argv: list[str] | None = None
) -> tuple[PPOConfig, str]:
    """``--preset NAME`` picks a preset; every other flag (one per :class:`PPOConfig` field, and the
    environment's :data:`ENV_FLAGS` and ``--env FIELD=VALUE``) overrides it.

    With ``--resume PATH`` the run's own config is read from the checkpoint first, so that the resumed run
    continues exactly; flags given alongside still override it (``--total-steps`` to extend a run).

    Args:
        presets: the configs ``--preset`` chooses from, by name.
        default: the preset without ``--preset``.
        description: the first line of ``--help``.
        argv: the arguments (default: ``sys.argv[1:]``).

    Returns:
        The config and the name of the preset it started from.
    """
    import tyro

    argv = sys.argv[1:] if argv is None else argv
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--preset", choices=sorted(presets), default=None)
    pre.add_argument("--resume", default=None)
    known, rest = pre.parse_known_args(argv)
    if known.resume and known.preset is not None:
        raise SystemExit("--preset does not apply with --resume: the run's config comes from its checkpoint")
    known.preset = default if known.preset is None else known.preset
    base = presets[known.preset]
    if known.resume:
        base = config_from_checkpoint(known.resume)
        rest = [*rest, "--resume", known.resume]
    env_parser = _env_parser()
    env_args, rest = env_parser.parse_known_args(rest)
    overrides = {k: v for k, v in vars(env_args).items() if k != "env" and v is not None}
    try:
        overrides.update(parse_overrides(env_args.env))
    except ValueError as err:
        raise SystemExit(str(err)) from None
    if overrides:
        try:
            base = dataclasses.replace(base, env={**base.env, **overrides})
        except (TypeError, ValueError) as err:
            raise SystemExit(f"bad environment override: {err}") from None
    env_help = env_parser.format_help().split("options:", 1)[-1].rstrip()
    description += f"\n\nPresets: {', '.join(sorted(presets))} (--preset NAME, default {default})."
    description += f"\n\nThe environment (PPOConfig.env, over the density's world):{env_help}"
    return tyro.cli(PPOConfig, default=base, args=rest, description=description), known.preset
