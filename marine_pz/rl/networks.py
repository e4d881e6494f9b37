"""The actor and critic networks (paper §5.1, Fig. 6)."""

from __future__ import annotations

import itertools

import numpy as np
import torch
from torch import nn

__all__ = ["ACTIVATIONS", "ActorCritic", "masked_logits", "sample_actions"]

ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}


def _mlp(sizes: list[int], activation: type[nn.Module], out_gain: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(itertools.pairwise(sizes)):
        last = i == len(sizes) - 2
        layer = nn.Linear(n_in, n_out)
        nn.init.orthogonal_(layer.weight, out_gain if last else np.sqrt(2))
        nn.init.zeros_(layer.bias)
        layers.append(layer)
        if not last:
            layers.append(activation())
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs of the same hidden structure (paper Fig. 6).

    Args:
        obs_dim: input size (832 = 4 stacked grids of 208 cells).
        n_actions: actor outputs (5).
        hidden: hidden layer sizes (paper: 512, 512, 512).
        activation: ``"tanh"`` or ``"relu"``.
    """

    def __init__(self, obs_dim: int, n_actions: int, hidden: tuple[int, ...], activation: str = "tanh") -> None:
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, got {activation!r}")
        act = ACTIVATIONS[activation]
        self.actor = _mlp([obs_dim, *hidden, n_actions], act, 0.01)
        self.critic = _mlp([obs_dim, *hidden, 1], act, 1.0)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """(B,) state values."""
        return self.critic(obs).squeeze(-1)

    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, n_actions) action logits."""
        return self.actor(obs)


def sample_actions(logits: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """Categorical samples by the Gumbel-max trick (one uniform draw per logit, from ``generator``)."""
    u = torch.rand(logits.shape, generator=generator).clamp_(1e-12, 1.0)
    return torch.argmax(logits - torch.log(-torch.log(u)), dim=-1)


def masked_logits(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Invalid-action masking (Huang & Ontañón 2022): the logits of the actions outside ``mask`` ((B, n_actions)
    bool, at least one True per row) set to the most negative float, so that sampling, log-probabilities and
    the entropy see only the admitted actions (their probabilities renormalised over them)."""
    return torch.where(mask, logits, torch.finfo(logits.dtype).min)
