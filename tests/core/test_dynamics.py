"""Nomoto dynamics and actions against closed forms (SPEC §3)."""

import itertools
import math

import numpy as np
import pytest

from marine_pz.core.config import DynamicsConfig
from marine_pz.core.dynamics import advance_position, apply_actions, nomoto_step

CFG = DynamicsConfig()
K, T = CFG.nomoto_gain, CFG.nomoto_time_constant


def analytic(t: float, rudder: float, r0: float = 0.0) -> tuple[float, float]:
    """Heading change and rate of turn of T·ṙ + r = K·δ after t seconds with a constant rudder."""
    steady = K * rudder
    rate = steady + (r0 - steady) * math.exp(-t / T)
    turned = steady * t + (r0 - steady) * T * (1 - math.exp(-t / T))
    return turned, rate


@pytest.mark.parametrize(("rudder", "r0"), [(20.0, 0.0), (-5.0, 3.0), (10.0, -10.8), (0.0, 7.0)])
def test_zero_order_hold_matches_the_analytic_solution(rudder, r0):
    heading, rate = np.array([10.0]), np.array([r0])
    for step in range(1, 8):
        heading, rate = nomoto_step(heading, rate, np.array([rudder]), CFG)
        turned, expected_rate = analytic(step, rudder, r0)
        assert rate[0] == pytest.approx(expected_rate, abs=1e-9)
        assert heading[0] == pytest.approx((10.0 + turned) % 360.0, abs=1e-9)


def test_steady_turn_at_full_rudder_is_10_8_deg_per_s():
    assert CFG.steady_turn_rate == pytest.approx(10.8)
    heading, rate = np.zeros(1), np.zeros(1)
    for _ in range(30):
        previous = heading.copy()
        heading, rate = nomoto_step(heading, rate, np.array([20.0]), CFG)
    assert rate[0] == pytest.approx(10.8, abs=1e-9)
    assert (heading[0] - previous[0]) % 360 == pytest.approx(10.8, abs=1e-9)


def test_stable_at_one_second_steps_where_euler_is_not():
    # Euler would multiply the transient by (1 - Δt/T) = -1.86 each step; the exact step by e^(-1/0.35).
    rate = np.array([50.0])
    heading = np.zeros(1)
    transients = []
    for _ in range(10):
        heading, rate = nomoto_step(heading, rate, np.zeros(1), CFG)
        transients.append(abs(rate[0]))
    assert all(b < a for a, b in itertools.pairwise(transients))
    assert transients[-1] < 1e-9
    assert 1 - CFG.dt / T < -1  # explicit Euler's factor: unstable


def test_heading_wraps_to_0_360():
    heading, _ = nomoto_step(np.array([355.0]), np.array([10.8]), np.array([20.0]), CFG)
    assert 0 <= heading[0] < 360
    assert heading[0] == pytest.approx((355 + 10.8) % 360)
    heading, _ = nomoto_step(np.array([3.0]), np.array([-10.8]), np.array([-20.0]), CFG)
    assert heading[0] == pytest.approx(3 - 10.8 + 360)


def test_position_update_nautical_convention():
    # 20 m/s for 2 s ends 40 m away (HighwayEnv style): north is +y, east is +x.
    x, y = np.zeros(4), np.zeros(4)
    for _ in range(2):
        x, y = advance_position(x, y, np.array([0.0, 90.0, 180.0, 270.0]), np.full(4, 20.0), 1.0)
    np.testing.assert_allclose(x, [0, 40, 0, -40], atol=1e-9)
    np.testing.assert_allclose(y, [40, 0, -40, 0], atol=1e-9)


def test_actions_and_clipping():
    speed = np.array([3.0, 3.0, 3.0, 3.0, 3.0, 5.0, 1.0, 3.0, 3.0])
    rudder = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -20.0, 20.0])
    actions = np.array([0, 1, 2, 3, 4, 1, 2, 3, 4])
    s, r = apply_actions(speed, rudder, actions, CFG)
    np.testing.assert_allclose(s, [3.0, 3.5, 2.5, 3.0, 3.0, 5.0, 1.0, 3.0, 3.0])
    np.testing.assert_allclose(r, [0.0, 0.0, 0.0, -5.0, 5.0, 0.0, 0.0, -20.0, 20.0])


def test_invalid_dynamics_config():
    with pytest.raises(ValueError, match="speed_min"):
        DynamicsConfig(speed_min=6.0)
    with pytest.raises(ValueError, match="nomoto_time_constant"):
        DynamicsConfig(nomoto_time_constant=0.0)
