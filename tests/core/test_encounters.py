"""The COLREG reward shaping (``colreg_penalty``): the world's online encounter judge against the evaluation's."""

import numpy as np
import pytest

from marine_pz.core.config import EnvConfig
from marine_pz.core.encounters import NOT_JUDGED, VIOLATION, EncounterTracker
from marine_pz.core.world import World
from marine_pz.eval import GoalSeeker, RandomController
from marine_pz.eval.colregs_compliance import judge_encounters, track_records

FLEET = {"n_agents": 4, "n_movers": 2, "n_static": 2}


def play(config: EnvConfig, n_envs: int, seed: int, controller) -> tuple[dict, np.ndarray, np.ndarray]:
    """One episode per environment, recorded as the evaluation records it; the world's per-agent
    violation counts and rewards summed over the episode."""
    w = World(config, n_envs, rng=np.random.default_rng(seed))
    w.reset()
    grids = w.observe()
    records = {"trajectories": [], "alive": [], "classes": []}
    violations = np.zeros((n_envs, w.n_agents), int)
    shaped = np.zeros((n_envs, w.n_agents))
    while True:
        records["trajectories"].append(np.stack([w.x, w.y, w.heading, w.speed], -1))
        records["alive"].append(w.alive.copy())
        records["classes"].append(w.classes.copy())
        if not w.alive.any():
            break
        result = w.step(controller.actions(w, grids))
        if config.episode.colreg_penalty > 0:
            violations += result.colreg_violations
            base = np.array([0.0, -1.0, -1.0, -1.0, 5.0, 0.0])[result.outcome]
            shaped += result.reward - base
        else:
            assert result.colreg_violations is None
        grids = w.observe()
    return records, violations, shaped


def track(records: dict, n_agents: int, verdict_at_cpa: bool):
    """Every verdict of a tracker driven over recorded episodes as the evaluation drives it."""
    E, N, _ = records["trajectories"][0].shape
    tracker = EncounterTracker(E, n_agents, N, horizon=120.0, jump=175.0, safe_distance=26.0,
                               verdict_at_cpa=verdict_at_cpa)  # fmt: skip
    return track_records(tracker, records["trajectories"], records["alive"], records["classes"])


@pytest.mark.parametrize("scope", ["all", "at_risk"])
@pytest.mark.parametrize("controller", [GoalSeeker(), RandomController(3)], ids=["goal_seeker", "random"])
def test_world_penalises_exactly_the_encounters_judged_non_compliant(controller, scope):
    config = EnvConfig.from_flat(**FLEET, colreg_penalty=0.25, colreg_penalty_scope=scope)
    records, violations, shaped = play(config, 48, 7, controller)
    early = track(records, 4, verdict_at_cpa=True)
    expected = np.zeros_like(violations)
    bad = early.verdict == VIOLATION
    if scope == "at_risk":
        assert (bad & (early.dcpa_at_start >= 26.0)).any()  # some violations are not at risk
        bad &= early.dcpa_at_start < 26.0
    np.add.at(expected, (early.env[bad], early.agent[bad]), 1)
    assert expected.sum() > 5  # a real test: many violations in these episodes
    np.testing.assert_array_equal(violations, expected)
    np.testing.assert_allclose(shaped, -0.25 * expected, atol=1e-6)


@pytest.mark.parametrize("controller", [GoalSeeker(), RandomController(3)], ids=["goal_seeker", "random"])
def test_verdicts_at_cpa_are_the_evaluations_verdicts_where_the_first_approach_is_the_closest(controller):
    config = EnvConfig.from_flat(**FLEET)
    records, _, _ = play(config, 48, 11, controller)
    judged = judge_encounters(records["trajectories"], records["alive"], records["classes"], 4, config)
    early = track(records, 4, verdict_at_cpa=True)
    # The last verdict of each encounter (a give-way encounter may be judged again, non-compliant).
    by_start = {(e, a, j, s): k for k, (e, a, j, s) in enumerate(zip(early.env, early.agent, early.other,
                                                                      early.start_step, strict=True))}  # fmt: skip
    assert len(by_start) == len(judged) and len(early) >= len(judged)
    keys = list(zip(early.env, early.agent, early.other, early.start_step, strict=True))
    violations = [keys[k] for k in np.flatnonzero(early.verdict == VIOLATION)]
    assert len(violations) == len(set(violations))  # never penalised twice
    assert len(early) > len(judged) or controller.__class__ is RandomController  # re-judged give-ways happen
    same_cpa = 0
    for enc in judged:
        k = by_start[(enc.env, enc.agent, enc.other, enc.start_step)]
        assert early.end_step[k] <= enc.end_step and early.cpa_step[k] <= enc.cpa_step
        if early.cpa_step[k] == enc.cpa_step:
            same_cpa += 1
            verdict = None if early.verdict[k] == NOT_JUDGED else bool(early.verdict[k])
            assert verdict == enc.compliant
            assert early.cpa_distance[k] == enc.cpa_distance and early.bearing_at_cpa[k] == enc.bearing_at_cpa
    # Coverage of the comparison: most encounters have one closest approach (random ships wiggle more).
    assert same_cpa > 0.75 * len(judged) and len(judged) > 50


def test_the_penalty_leaves_the_episodes_unchanged():
    plain, _, _ = play(EnvConfig.from_flat(**FLEET), 16, 2, GoalSeeker())
    shaped, violations, _ = play(EnvConfig.from_flat(**FLEET, colreg_penalty=1.0), 16, 2, GoalSeeker())
    assert violations.sum() > 0
    for key in plain:
        assert len(plain[key]) == len(shaped[key])
        for a, b in zip(plain[key], shaped[key], strict=True):
            np.testing.assert_array_equal(a, b)


def test_the_penalty_is_subtracted_from_the_float32_reward_of_each_violation():
    config = EnvConfig.from_flat(**FLEET, colreg_penalty=0.1)
    w = World(config, 16, rng=np.random.default_rng(4), auto_reset="env")
    w.reset()
    seeker, seen = GoalSeeker(), 0
    for _ in range(300):
        w.observe()
        result = w.step(seeker.actions(w, None))
        assert result.reward.dtype == np.float32
        base = w._reward_of[result.outcome]
        expected = base - np.float32(0.1) * result.colreg_violations.astype(np.float32)
        np.testing.assert_array_equal(result.reward, expected)
        seen += int(result.colreg_violations.sum())
    assert seen > 0


def test_auto_reset_judges_each_episode_on_its_own():
    # With auto_reset="env" the world restarts finished environments; the judge must not join the last
    # step of one episode to the first of the next (a jump of every ship), nor lose the final encounters.
    config = EnvConfig.from_flat(**FLEET, colreg_penalty=0.5)
    w = World(config, 32, rng=np.random.default_rng(4), auto_reset="env")
    w.reset()
    seeker, total, restarts = GoalSeeker(), 0, 0
    for _ in range(400):
        w.observe()
        result = w.step(seeker.actions(w, None))
        total += int(result.colreg_violations.sum())
        restarts += int(result.env_done.sum())
        # A restarted environment only holds encounters begun at its initial state.
        started = w.encounters.active[result.env_done]
        assert (w.encounters.start[result.env_done][started] == w.encounters.t).all()
    assert restarts > 20 and total > 0


def test_the_running_encounters_are_part_of_the_world_state():
    config = EnvConfig.from_flat(**FLEET, colreg_penalty=0.5)
    a = World(config, 16, rng=np.random.default_rng(1), auto_reset="env")
    a.reset()
    rng = np.random.default_rng(0)
    for _ in range(60):
        a.observe()
        a.step(rng.integers(0, 5, (16, 4)))
    b = World(config, 16, rng=np.random.default_rng(99), auto_reset="env")
    b.set_state(a.get_state())
    count_a = count_b = 0
    for _ in range(150):
        actions = rng.integers(0, 5, (16, 4))
        a.observe(), b.observe()
        ra, rb = a.step(actions), b.step(actions)
        np.testing.assert_array_equal(ra.reward, rb.reward)
        count_a += ra.colreg_violations.sum()
        count_b += rb.colreg_violations.sum()
    assert count_a == count_b > 0
    plain = {k: v for k, v in a.get_state().items() if not k.startswith("encounters_")}
    with pytest.raises(ValueError, match="COLREG encounters"):
        b.set_state(plain)


@pytest.mark.parametrize("value", [-0.1, float("nan"), True, "1"])
def test_colreg_penalty_must_be_a_non_negative_number(value):
    with pytest.raises(ValueError, match="colreg_penalty"):
        EnvConfig.from_flat(colreg_penalty=value)


def test_colreg_penalty_scope_is_checked():
    with pytest.raises(ValueError, match="colreg_penalty_scope"):
        EnvConfig.from_flat(colreg_penalty=1.0, colreg_penalty_scope="risky")


def test_tracker_state_shapes_are_checked():
    t = EncounterTracker(2, 1, 3, horizon=120.0, jump=175.0, safe_distance=26.0)
    state = t.state_dict()
    state["min_d"] = np.zeros((2, 1, 4))
    with pytest.raises(ValueError, match="min_d"):
        t.load_state_dict(state)


def test_tracker_state_missing_an_array_is_named():
    t = EncounterTracker(2, 1, 3, horizon=120.0, jump=175.0, safe_distance=26.0)
    state = t.state_dict()
    del state["start_bearing"]  # as saved before the bearing at the start was tracked
    with pytest.raises(ValueError, match="lacks start_bearing"):
        t.load_state_dict(state)
