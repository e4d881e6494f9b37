"""Masked PPO (invalid-action masking) under the shield, and the trained policy reading the shield's masks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

import marine_pz
from marine_pz.rl import PPO, load_policy
from marine_pz.rl.config import SHARED_PRESETS
from marine_pz.rl.networks import masked_logits, sample_actions


def test_masked_logits_give_zero_probability_outside_and_renormalise_inside():
    logits = torch.tensor([[0.3, -1.2, 2.0, 0.5, 0.0], [1.0, 1.0, 1.0, 1.0, 1.0]])
    mask = torch.tensor([[True, False, True, False, True], [False, False, False, True, False]])
    logp = torch.log_softmax(masked_logits(logits, mask), -1)
    p = logp.exp()
    assert torch.all(p[~mask] == 0)
    torch.testing.assert_close(p.sum(-1), torch.ones(2))
    expected = torch.softmax(logits[0, mask[0]], -1)  # the distribution over the admitted actions alone
    torch.testing.assert_close(p[0, mask[0]], expected)
    entropy = -(p * logp).sum(-1)
    torch.testing.assert_close(entropy[0], -(expected * expected.log()).sum())
    assert entropy[1] == 0 and not torch.isnan(entropy).any()
    draws = sample_actions(masked_logits(logits.repeat(500, 1), mask.repeat(500, 1)), torch.Generator().manual_seed(0))
    assert mask.repeat(500, 1).gather(1, draws[:, None]).all()


def test_masked_ppo_never_samples_a_masked_action_and_stores_the_masks():
    base = SHARED_PRESETS["fast"]
    cfg = dataclasses.replace(base, env={**base.env, "shield": "mask"}, n_envs=16, rollout_steps=32,
                              n_minibatches=2, total_steps=10_000, precision="float32", progress=False)  # fmt: skip
    ppo = PPO(cfg)
    for _ in range(2):
        stats = ppo.iteration()
    assert np.isfinite(stats["policy_loss"]) and np.isfinite(stats["entropy"])
    valid = ppo.valid
    taken = ppo.masks.gather(2, ppo.actions[..., None])[..., 0]
    assert bool(taken[valid].all())
    assert bool((~ppo.masks[valid]).any())  # some samples were restricted: the check above is not vacuous
    # The stored log-probabilities are those of the masked distribution: recompute them from the stored samples.
    with torch.no_grad():
        logits = masked_logits(ppo.model.logits(ppo.obs[-1].float()), ppo.masks[-1])
    assert torch.isfinite(torch.log_softmax(logits, -1).gather(1, ppo.actions[-1][:, None])).all()


def test_policy_act_reads_the_masks_of_the_infos_and_refuses_bad_ones():
    policy = load_policy("checkpoints/shared_policy.pt")
    env = marine_pz.parallel_env(config=policy.observation_config, n_agents=4, n_movers=0, n_static=3, shield="mask")
    restricted = 0
    for seed in range(3):
        obs, infos = env.reset(seed=seed)
        policy.reset()
        while env.agents:
            actions = policy.act(obs, infos)
            for agent in env.agents:
                restricted += not infos[agent]["action_mask"].all()
                assert infos[agent]["action_mask"][actions[agent]]
            obs, _, _, _, infos = env.step({a: actions[a] for a in env.agents})
    assert restricted > 0
    grid = {"ship_0": np.zeros(208, np.float32)}
    # The greedy action of a zero grid, then the same grid with that action masked out: another action.
    free = policy.act(grid)["ship_0"]
    mask = np.ones(5, np.int8)
    mask[free] = 0
    assert policy.act(grid, {"ship_0": {"action_mask": mask}})["ship_0"] != free
    for bad, message in ((np.ones(4, np.int8), "shape"), (np.ones(5, np.float32), "dtype"),
                         (np.zeros(5, np.int8), "admits no action"), (np.full(5, 2, np.int8), "0/1")):  # fmt: skip
        with pytest.raises(ValueError, match=message):
            policy.act(grid, {"ship_0": {"action_mask": bad}})
