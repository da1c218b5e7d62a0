"""Γ, ∇Γ and the surface distance against analytic values, finite differences and brute force."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from glintguard_common.superellipsoid import (
    ObstacleArrays,
    SuperEllipsoid,
    distance_to_surface,
    fibonacci_sphere,
    gamma,
    gamma_and_grad,
)


def arrays(*obs):
    return ObstacleArrays.from_obstacles(list(obs))


@pytest.mark.parametrize("exponents", [(1, 1, 1), (2, 2, 1), (1, 3, 2)])
def test_gamma_analytic_points(exponents):
    o = arrays(SuperEllipsoid(center=[1, 2, 3], semi_axes=[4, 5, 6], exponents=exponents))
    p, q, r = exponents
    pts = np.array([[1, 2, 3], [5, 2, 3], [1, 7, 3], [1, 2, -3], [9, 2, 3]], float)
    expected = [0.0, 1.0, 1.0, 1.0, 2.0 ** (2 * p)]
    np.testing.assert_allclose(gamma(pts, o)[:, 0], expected, atol=1e-12)


def test_gamma_rotated_and_expanded():
    yaw = np.deg2rad(30)
    o = arrays(SuperEllipsoid(center=[0, 0, 0], semi_axes=[10, 2, 5], yaw=yaw, expansion=[1.5, 1.5, 1.5]))
    along = 15 * np.array([np.cos(yaw), np.sin(yaw), 0])  # end of the expanded long axis
    across = 3 * np.array([-np.sin(yaw), np.cos(yaw), 0])
    np.testing.assert_allclose(gamma(np.array([along, across]), o)[:, 0], [1.0, 1.0], atol=1e-12)


def test_motion_model():
    o = SuperEllipsoid(center=[0, 0, 50], semi_axes=[10, 8, 40], velocity=[1, -2, 0], growth=[0.5, -1, 0])
    later = o.at(4.0)
    np.testing.assert_allclose(later.center, [4, -8, 50])
    np.testing.assert_allclose(later.semi_axes, [12, 4, 40])
    np.testing.assert_allclose(o.at(100.0).semi_axes[1], 0.5)  # clamped
    c, a = arrays(o).at(np.array([4.0]))
    np.testing.assert_allclose(c[0, 0], later.center)
    np.testing.assert_allclose(a[0, 0], later.semi_axes)


@settings(max_examples=60)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.sampled_from([1.0, 2.0, 1.5]),
       st.floats(0, 3.1))
def test_gradient_matches_finite_differences(x, y, z, e, yaw):
    o = arrays(SuperEllipsoid(center=[3, -2, 1], semi_axes=[7, 4, 9], exponents=[e, 1.0, 2.0], yaw=yaw))
    p = np.array([3 + 9 * x, -2 + 9 * y, 1 + 9 * z])
    _, grad = gamma_and_grad(p, o)
    h = 1e-6
    fd = [(gamma(p + h * d, o) - gamma(p - h * d, o))[0] / (2 * h) for d in np.eye(3)]
    np.testing.assert_allclose(grad[0], fd, rtol=1e-4, atol=1e-6)


def test_invalid_obstacles_rejected():
    with pytest.raises(ValueError):
        SuperEllipsoid(center=[0, 0, 0], semi_axes=[1, 0, 1])
    with pytest.raises(ValueError):
        SuperEllipsoid(center=[0, 0, 0], semi_axes=[1, -2, 1])
    with pytest.raises(ValueError):
        SuperEllipsoid(center=[0, np.nan, 0], semi_axes=[1, 1, 1])


def test_distance_sphere_is_exact():
    pts = np.array([[20.0, 0, 0], [0, 0, 13], [3, 4, 0], [6, 8, 0]])
    d = distance_to_surface(pts, np.zeros(3), np.full(3, 5.0), np.ones(3), 0.0)
    np.testing.assert_allclose(d, [15.0, 8.0, 0.0, 5.0], atol=1e-6)


@pytest.mark.parametrize("exponents,yaw", [((1, 1, 1), 0.3), ((2, 2, 2), 1.0), ((1, 2, 3), 2.0)])
def test_distance_matches_brute_force(exponents, yaw):
    rng = np.random.default_rng(1)
    axes, exps = np.array([12.0, 6.0, 20.0]), np.array(exponents, float)
    center = np.array([5.0, -3.0, 80.0])
    # brute force: a dense surface sample in world coordinates
    s = fibonacci_sphere(400_000)
    surf = np.sign(s) * axes * np.abs(s) ** (1 / exps)
    c, sn = np.cos(yaw), np.sin(yaw)
    world = np.stack((c * surf[:, 0] - sn * surf[:, 1], sn * surf[:, 0] + c * surf[:, 1], surf[:, 2]), 1) + center
    pts = center + rng.uniform(-40, 40, (12, 3))
    o = arrays(SuperEllipsoid(center=center, semi_axes=axes, exponents=exps, yaw=yaw))
    outside = gamma(pts, o)[:, 0] > 1
    brute = np.array([np.min(np.linalg.norm(world - p, axis=1)) for p in pts])
    d = distance_to_surface(pts, center, axes, exps, yaw)
    np.testing.assert_allclose(d[outside], brute[outside], atol=0.05)
    assert np.all(d[~outside] == 0.0)
