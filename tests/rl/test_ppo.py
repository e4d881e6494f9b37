"""PPO, frame stacking, checkpoints and policies (SPEC §5, §8)."""

import copy
import dataclasses

import numpy as np
import pytest
import supersuit as ss
import torch
from helpers import run_ppo

import marine_pz
from marine_pz.rl import PPO, PRESETS, CheckpointError, FrameStack, PPOConfig, load_policy, save_checkpoint

TINY = dataclasses.replace(
    PRESETS["fast"], n_envs=8, rollout_steps=16, total_steps=10_000, hidden=(32, 32), torch_threads=1,
    eval_every_s=0.0, progress=False, precision="float32",
)  # fmt: skip


def test_frame_stack_matches_supersuit_frame_stack_v1():
    env = ss.frame_stack_v1(marine_pz.parallel_env(n_agents=2), 4)
    raw = marine_pz.parallel_env(n_agents=2)
    stacked, _ = env.reset(seed=3)
    obs, _ = raw.reset(seed=3)
    stack = FrameStack(2, 208, 4)
    rng = np.random.default_rng(0)
    for step in range(12):
        ours = stack.push(np.stack([obs[a] for a in raw.possible_agents]))
        for i, a in enumerate(raw.possible_agents):
            np.testing.assert_array_equal(ours[i], stacked[a])
        if step == 0:
            assert not ours[:, :624].any()  # zero padding after reset, the newest grid last
        if len(raw.agents) < 2:
            break
        actions = {a: int(rng.integers(5)) for a in raw.agents}
        obs, *_ = raw.step(actions)
        stacked, *_ = env.step(actions)


def test_frame_stack_reset_clears_only_the_given_rows():
    stack = FrameStack(3, 2, 2)
    stack.push(np.ones((3, 2)))
    stack.push(2 * np.ones((3, 2)))
    stack.reset(np.array([False, True, False]))
    out = stack.push(3 * np.ones((3, 2)))
    np.testing.assert_array_equal(out, [[2, 2, 3, 3], [0, 0, 3, 3], [2, 2, 3, 3]])


@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_ppo_update_learns_a_contextual_bandit(precision):
    # Reward 1 for action 1 in any state, every step an episode: the update must raise P(action 1).
    ppo = PPO(dataclasses.replace(TINY, learning_rate=3e-3, ent_coef=0.0, precision=precision))
    gen = torch.Generator().manual_seed(0)
    T, R = ppo.obs.shape[:2]

    ppo.obs.copy_(torch.rand(ppo.obs.shape, generator=gen))
    obs = ppo.obs.float()  # the stored grids, at the storage's precision

    def p_action_1() -> float:
        with torch.no_grad():
            return torch.softmax(ppo.model.logits(obs.reshape(T * R, -1)), -1)[:, 1].mean().item()

    before = p_action_1()
    for _ in range(15):
        with torch.no_grad():
            logits = ppo.model.logits(obs)
            ppo.values.copy_(ppo.model.value(obs))
        actions = torch.distributions.Categorical(logits=logits).sample()
        ppo.actions.copy_(actions)
        ppo.logprobs.copy_(torch.log_softmax(logits, -1).gather(-1, actions[..., None]).squeeze(-1))
        ppo.rewards.copy_((actions == 1).float())
        ppo.dones.fill_(1.0)
        ppo.valid.fill_(True)
        ppo.update()
    assert before < 0.3 and p_action_1() > 0.9


def test_bfloat16_storage_of_the_grids_is_exact():
    # At bfloat16 the rollout stores its grids as bfloat16: the update must be the one it makes from the
    # float32 grids, since autocast rounds the networks' input to bfloat16 anyway.
    ppo = PPO(dataclasses.replace(TINY, precision="bfloat16"))
    ppo.collect()
    assert ppo.obs.dtype == torch.bfloat16 and ppo.obs.any()
    model, optimizer = copy.deepcopy(ppo.model.state_dict()), copy.deepcopy(ppo.optimizer.state_dict())
    generator = ppo.generator.get_state()
    stats = [ppo.update()]
    weights = [p.detach().clone() for p in ppo.model.parameters()]
    ppo.model.load_state_dict(model)
    ppo.optimizer.load_state_dict(optimizer)
    ppo.generator.set_state(generator)
    ppo.obs = ppo.obs.float()
    stats.append(ppo.update())
    assert stats[0] == stats[1]
    for a, b in zip(weights, ppo.model.parameters(), strict=True):
        torch.testing.assert_close(a, b.detach(), rtol=0, atol=0)


def test_advantages_are_masked_and_cut_at_episode_ends():
    ppo = PPO(dataclasses.replace(TINY, gae_lambda=1.0, gamma=0.5))
    ppo.rewards.zero_()
    ppo.values.zero_()
    ppo.dones.zero_()
    ppo.valid.fill_(True)
    ppo.rewards[3, 0], ppo.dones[3, 0] = 4.0, 1.0  # row 0: an episode ends at t = 3 with +4
    ppo.valid[5:, 1] = False  # row 1: its ship is gone from t = 5 on
    ppo.dones[4, 1] = 1.0
    ppo.rewards[4, 1] = -1.0
    with torch.no_grad():
        ppo.next_obs.zero_()
    adv, ret = ppo.advantages()
    # Monte-Carlo returns with γ = 0.5 and zero values: 4 · 0.5^(3 - t) before the end, nothing after.
    np.testing.assert_allclose(adv[:4, 0].numpy(), [0.5, 1.0, 2.0, 4.0])
    assert not adv[4:, 0].any()  # the next episode does not see the reward of the last
    np.testing.assert_allclose(adv[:5, 1].numpy(), [-1 / 16, -1 / 8, -1 / 4, -1 / 2, -1])
    assert not adv[5:, 1].any()
    torch.testing.assert_close(ret, adv + ppo.values)


def test_collect_counts_only_live_ships_and_fills_every_row():
    cfg = dataclasses.replace(TINY, env={"n_agents": 3, "n_movers": 0, "n_static": 3}, auto_reset="env")
    ppo = PPO(cfg)
    ppo.collect()
    valid = ppo.valid.numpy()
    assert ppo.counters.global_step == int(valid.sum())
    # A ship's rows are valid until its episode ends, then invalid until its environment restarts.
    dones = ppo.dones.numpy()
    for r in range(valid.shape[1]):
        for t in range(valid.shape[0] - 1):
            if valid[t, r] and not dones[t, r]:
                assert valid[t + 1, r]  # a live ship that did not finish is still sampled
            if not valid[t, r]:
                assert dones[t, r] == 1  # an invalid sample cuts the return recursion
    ship = dataclasses.replace(cfg, auto_reset="ship")
    ppo = PPO(ship)
    ppo.collect()
    assert ppo.valid.all() and ppo.counters.global_step == ppo.valid.numel()


@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_resume_reproduces_the_next_update_exactly(tmp_path, precision):
    cfg = dataclasses.replace(TINY, precision=precision)
    straight = run_ppo(3, cfg)
    resumed = run_ppo(3, cfg, checkpoint_at=2, tmp_path=tmp_path)
    for (name, a), (_, b) in zip(straight.model.state_dict().items(), resumed.model.state_dict().items(), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0, msg=name)
    np.testing.assert_array_equal(straight.world.x, resumed.world.x)
    assert straight.counters.global_step == resumed.counters.global_step


def test_checkpoint_round_trip_and_policy(tmp_path):
    ppo = PPO(TINY)
    ppo.iteration()
    path = save_checkpoint(ppo.state_dict(), tmp_path / "ckpt.pt")
    policy = load_policy(path)
    env = marine_pz.parallel_env(n_agents=3)
    obs, _ = env.reset(seed=0)
    actions = policy.act(obs)
    assert set(actions) == set(env.agents) and all(0 <= a < 5 for a in actions.values())
    with torch.no_grad():
        expected = (
            ppo.model.logits(
                torch.zeros(1, 832).index_put_(
                    (torch.tensor([0]), torch.arange(624, 832)), torch.from_numpy(obs["ship_0"])
                )
            )
            .argmax()
            .item()
        )
    assert actions["ship_0"] == expected  # the first call sees the zero-padded stack
    policy.reset()
    assert policy.act(obs) == actions
    with pytest.raises(ValueError, match="shape"):
        policy.act({"ship_0": np.zeros(10)})


def test_load_policy_errors_name_the_file_and_problem(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nope\.pt"):
        load_policy(tmp_path / "nope.pt")
    ppo = PPO(TINY)
    good = save_checkpoint(ppo.state_dict(), tmp_path / "good.pt")
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[:2000])
    with pytest.raises(CheckpointError, match=r"truncated\.pt.*not readable"):
        load_policy(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 10)
    with pytest.raises(CheckpointError, match=r"garbage\.pt"):
        load_policy(garbage)
    foreign = tmp_path / "foreign.pt"
    torch.save({"state_dict": {"w": torch.zeros(2)}}, foreign)
    with pytest.raises(CheckpointError, match=r"foreign\.pt.*not a marine_pz PPO checkpoint"):
        load_policy(foreign)
    mismatched = tmp_path / "mismatched.pt"
    state = ppo.state_dict()
    state["policy"]["hidden"] = [64, 64]
    torch.save(state, mismatched)
    with pytest.raises(CheckpointError, match=r"mismatched\.pt.*matching network"):
        load_policy(mismatched)


def test_resuming_a_checkpoint_without_a_training_state_names_what_it_lacks():
    ppo = PPO(TINY)
    ppo.iteration()
    full = ppo.state_dict()
    for key in ("optimizer", "world", "torch_generator", "next_obs"):
        state = {k: v for k, v in full.items() if k != key}
        with pytest.raises(CheckpointError, match=rf"cannot be resumed: it lacks \['{key}'\]"):
            PPO(TINY).load_state_dict(state)
    state = copy.deepcopy(full)
    del state["world"]["rng"]
    with pytest.raises(CheckpointError, match=r"world state lacks field\(s\) \['rng'\]"):
        PPO(TINY).load_state_dict(state)
    state = copy.deepcopy(full)
    del state["world"]["heading"]
    with pytest.raises(CheckpointError, match=r"\['heading'\]"):
        PPO(TINY).load_state_dict(state)


def test_resume_takes_the_configured_adam_eps_and_constant_learning_rate():
    # The optimiser's saved state carries its hyperparameters; a resumed run uses its own config's.
    cfg = dataclasses.replace(TINY, anneal_lr=False, learning_rate=1e-3)
    ppo = PPO(cfg)
    ppo.iteration()
    state = ppo.state_dict()
    changed = PPO(dataclasses.replace(cfg, learning_rate=1e-5, adam_eps=1e-3))
    changed.load_state_dict(state)
    assert [(g["lr"], g["eps"]) for g in changed.optimizer.param_groups] == [(1e-5, 1e-3)]
    same = PPO(cfg)
    same.load_state_dict(state)  # nothing changed: the saved values, so the run continues exactly
    assert [(g["lr"], g["eps"]) for g in same.optimizer.param_groups] == [(1e-3, cfg.adam_eps)]


def test_a_saved_checkpoint_is_an_ordinary_file_for_the_umask(tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        path = save_checkpoint({"format": "x"}, tmp_path / "latest.pt")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644  # not mkstemp's private 0600


def test_atomic_save_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "latest.pt"
    save_checkpoint({"format": "x"}, target)
    original = target.read_bytes()

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(torch, "save", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        save_checkpoint({"format": "y"}, target)
    assert target.read_bytes() == original
    assert [p.name for p in tmp_path.iterdir()] == ["latest.pt"]


@pytest.mark.parametrize(
    ("field", "value"),
    [("n_envs", 0), ("gamma", 1.5), ("auto_reset", "sometimes"), ("hidden", ()), ("activation", "gelu"),
     ("learning_rate", 0.0), ("precision", "float16")],
)  # fmt: skip
def test_invalid_ppo_config(field, value):
    with pytest.raises(ValueError, match=field):
        PPOConfig(**{field: value})


def test_environment_overrides_are_checked_by_the_environment_config():
    with pytest.raises(ValueError, match="n_movers"):
        PPOConfig(env={"n_movers": -1})
    with pytest.raises(TypeError, match="no_such_field"):
        PPOConfig(env={"no_such_field": 1})
    cfg = PPOConfig(density=2, env={"n_agents": 3, "cone_half_angle": 30.0})
    assert cfg.n_agents == 3 and cfg.env_config.grid.cone_half_angle == 30.0
    assert cfg.env_config.world.n_movers == 2 and cfg.env_config.world.n_static == 2  # the density's world


def test_a_config_saved_before_env_existed_reads_its_world_fields_as_overrides():
    saved = dataclasses.asdict(PRESETS["fast"])
    saved.pop("env")
    saved.update(n_agents=4, n_movers=0, n_static=None, colregs=False, colreg_reading="paper", colreg_penalty=3.0)
    cfg = PPOConfig.from_dict(saved)
    assert cfg.env == {"n_agents": 4, "n_movers": 0, "colregs": False, "colreg_reading": "paper", "colreg_penalty": 3.0}
    assert cfg.env_config.world.n_static == cfg.density  # None: the density's
    with pytest.raises(ValueError, match="no_such_field"):
        PPOConfig.from_dict({**saved, "no_such_field": 1})


def test_minibatches_of_one_sample_are_refused_and_a_lone_sample_never_poisons_the_weights():
    with pytest.raises(ValueError, match="at least 2 per minibatch"):
        PPOConfig(n_envs=1, rollout_steps=4, n_minibatches=4)
    # In the shared world a batch holds only the ships at sea: a minibatch can still come down to one
    # sample; its advantage is then used as it is rather than normalised to NaN.
    ppo = PPO(dataclasses.replace(TINY, n_envs=1, rollout_steps=4, n_minibatches=2))
    ppo.collect()
    ppo.valid[:] = False
    ppo.valid[0, 0] = True
    ppo.update()
    assert all(torch.isfinite(p).all() for p in ppo.model.parameters())


def test_paper_preset_is_spec_section_8():
    p = PRESETS["paper"]
    assert (p.hidden, p.learning_rate, p.gamma, p.clip_coef, p.batch_size) == ((512, 512, 512), 1e-4, 0.99, 0.1, 30_000)
    assert (p.n_minibatches, p.vf_coef, p.ent_coef, p.gae_lambda, p.frame_stack) == (10, 0.5, 0.01, 1.0, 4)


def test_bfloat16_warns_on_a_cpu_without_native_bfloat16(monkeypatch):
    for name in ("_is_amx_tile_supported", "_is_avx512_bf16_supported"):
        monkeypatch.setattr(torch.cpu, name, lambda: False, raising=False)
    with pytest.warns(UserWarning, match="precision float32"):
        PPO(dataclasses.replace(TINY, precision="bfloat16"))
