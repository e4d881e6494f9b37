"""The one ego-frame transform (x to starboard, y ahead) and its inverse."""

import numpy as np

from marine_pz.perception.ego import ego_frame, ego_frame32, to_world, world_frame


def test_a_ship_heading_east_has_north_on_its_port_side():
    c, s = np.cos(np.deg2rad(90.0)), np.sin(np.deg2rad(90.0))
    ex, ey = ego_frame(0.0, 10.0, c, s)  # 10 m north of a ship heading east: abeam to port
    assert np.isclose(ex, -10.0) and np.isclose(ey, 0.0, atol=1e-12)
    ex, ey = ego_frame(10.0, 0.0, c, s)  # 10 m east: dead ahead
    assert np.isclose(ex, 0.0, atol=1e-12) and np.isclose(ey, 10.0)


def test_world_frame_inverts_ego_frame_and_to_world_is_its_array_form():
    rng = np.random.default_rng(0)
    dx, dy, heading = rng.uniform(-200, 200, 100), rng.uniform(-200, 200, 100), rng.uniform(0, 360, 100)
    psi = np.deg2rad(heading)
    back = np.array([world_frame(*ego_frame(a, b, np.cos(p), np.sin(p)), np.cos(p), np.sin(p))
                     for a, b, p in zip(dx, dy, psi, strict=True)])  # fmt: skip
    np.testing.assert_allclose(back, np.stack([dx, dy], 1), atol=1e-9)
    ego = np.array([ego_frame(a, b, np.cos(p), np.sin(p)) for a, b, p in zip(dx, dy, psi, strict=True)])
    wx, wy = to_world(ego[:, 0], ego[:, 1], heading)
    np.testing.assert_allclose(np.stack([wx, wy], 1), np.stack([dx, dy], 1), atol=1e-9)


def test_the_float32_transform_rounds_each_product_then_the_sum():
    rng = np.random.default_rng(1)
    dx, dy, heading = rng.uniform(-200, 200, 1000), rng.uniform(-200, 200, 1000), rng.uniform(0, 360, 1000)
    c = np.cos(np.deg2rad(heading)).astype(np.float32).astype(np.float64)
    s = np.sin(np.deg2rad(heading)).astype(np.float32).astype(np.float64)
    got = np.array([ego_frame32(*args) for args in zip(dx, dy, c, s, strict=True)])
    # numpy: the product into a float32 array, then the float64 difference cast back
    ex = ((dx * c).astype(np.float32).astype(np.float64) - dy * s).astype(np.float32)
    ey = ((dx * s).astype(np.float32).astype(np.float64) + dy * c).astype(np.float32)
    np.testing.assert_array_equal(got, np.stack([ex, ey], 1))
    np.testing.assert_allclose(got, np.array([ego_frame(*a) for a in zip(dx, dy, c, s, strict=True)]), atol=1e-4)
