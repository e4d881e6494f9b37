"""The duties of SPEC §11 read from the judge's encounter state: anticipated from the first step of risk with the
judge's own ψ_ref and s_ref, dropped when the run breaks, confirmed from the third step."""

from __future__ import annotations

import numpy as np
import pytest

from marine_pz.core.config import JudgeConfig
from marine_pz.rules import JudgeTracker
from marine_pz.rules.duties import GIVE_WAY_DUTY, HOLD, NO_PORT, current_duties, duty_names


def crossing_steps(n_steps: int, break_at: int | None = None) -> np.ndarray:
    """``(T, 2, 4)`` states of a crossing: ship 0 northbound at 3 m/s with a slight turn to starboard (a rate at
    onset), ship 1 eastbound from its port bow (ship 0 stands on). From ``break_at`` on, ship 1 has turned back
    west (the risk of collision ends)."""
    states = np.zeros((n_steps, 2, 4))
    for k in range(n_steps):
        heading0 = 2.0 + 0.5 * k
        states[k, 0] = [175.0, 100.0 + 3.0 * k, heading0, 3.0]
        states[k, 1] = [105.0 + 3.0 * k, 170.0, 90.0, 3.0]
        if break_at is not None and k >= break_at:
            states[k, 1, 2] = 270.0
    return states


def duties_over(states: np.ndarray) -> tuple[list[dict[str, np.ndarray]], JudgeTracker]:
    tracker = JudgeTracker(1, 2, 2, JudgeConfig(), jump=175.0)
    out = []
    present = np.ones((1, 2), bool)
    for state in states:
        tracker.update(state[None], present)
        out.append(current_duties(tracker))
    return out, tracker


def test_a_duty_is_anticipated_from_the_first_step_of_risk_with_the_judges_course_and_speed():
    duties, tracker = duties_over(crossing_steps(6))
    first = duties[0]
    assert first["kind"][0, 0, 1] == HOLD | NO_PORT  # crossing stand-on: hold, and no port turn
    assert not first["confirmed"][0, 0, 1]
    assert first["k0"][0, 0, 1] == 0
    # The judge opens the encounter after three steps of risk, dated back to step 0, with the same references.
    confirmed = duties[2]
    assert confirmed["confirmed"][0, 0, 1] and confirmed["k0"][0, 0, 1] == 0
    enc = tracker.encounters
    assert enc.active[0, 0, 1] and enc.k0[0, 0, 1] == 0
    for d in duties[:3]:
        assert d["psi_ref"][0, 0, 1] == enc.psi_ref[0, 0, 1]
        assert d["speed_ref"][0, 0, 1] == enc.speed0[0, 0, 1] == 3.0
    # Ship 1 gives way to ship 0 (ship 0 on its starboard bow).
    assert duties[0]["kind"][0, 1, 0] == GIVE_WAY_DUTY
    assert duty_names(HOLD | NO_PORT) == ("hold", "no_port")


def test_the_course_at_onset_includes_the_rate_once_the_track_reaches_back_a_step():
    # Risk starts at step 1 here (ship 1 placed so), where ship 0's rate of turn of 0.5°/s is known.
    states = crossing_steps(6)[1:]
    states = np.concatenate([states[:1] * [1, 1, 1, 1], states])  # step 0: the same as step 1 ...
    states[0, 1, 2] = 270.0  # ... but ship 1 heading away: no risk at step 0
    states[0, 0, 2] = states[1, 0, 2] - 0.5
    duties, tracker = duties_over(states)
    assert duties[0]["kind"][0, 0, 1] == 0
    assert duties[1]["kind"][0, 0, 1] == HOLD | NO_PORT and duties[1]["k0"][0, 0, 1] == 1
    heading = states[1, 0, 2]
    assert duties[1]["psi_ref"][0, 0, 1] == pytest.approx(heading + 2.0 * 0.5)
    assert duties[3]["confirmed"][0, 0, 1] and tracker.encounters.psi_ref[0, 0, 1] == duties[1]["psi_ref"][0, 0, 1]


def test_an_anticipated_duty_is_dropped_when_the_run_breaks_before_three_steps():
    duties, tracker = duties_over(crossing_steps(5, break_at=2))
    assert duties[0]["kind"][0, 0, 1] == HOLD | NO_PORT and duties[1]["kind"][0, 0, 1] == HOLD | NO_PORT
    assert all(d["kind"][0, 0, 1] == 0 for d in duties[2:])
    assert not tracker.encounters.active.any()  # the judge never opened it either


def test_the_duties_end_with_the_window_or_where_the_range_opens():
    # Ship 1 crosses ahead and clears: after the CPA the range opens while both stay within 120 m. (The hold is
    # released before: ship 1 does not keep out of the way; the no-port duty stays to the CPA.)
    states = crossing_steps(40)
    window, _ = duties_over(states)
    tracker = JudgeTracker(1, 2, 2, JudgeConfig(), jump=175.0)
    opening = []
    for state in states:
        tracker.update(state[None], np.ones((1, 2), bool))
        opening.append(current_duties(tracker, hold_end="opening"))
    r = np.hypot(*(states[:, 1, :2] - states[:, 0, :2]).T)
    cpa = int(np.argmin(r))
    after = cpa + 2
    assert r[after] > r[after - 1] and r[after] < 120.0
    assert window[cpa - 1]["kind"][0, 0, 1] == NO_PORT == opening[cpa - 1]["kind"][0, 0, 1]
    assert opening[after]["kind"][0, 0, 1] == 0
    assert window[after]["kind"][0, 0, 1] == NO_PORT


def test_bad_choices_are_refused_by_name():
    tracker = JudgeTracker(1, 2, 2, JudgeConfig())
    with pytest.raises(ValueError, match="release"):
        current_duties(tracker, release="never")
