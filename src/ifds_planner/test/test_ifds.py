"""IFDS modulation: no inflow at the surface, reference far away, finite everywhere, flow around a sphere."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, fibonacci_sphere, gamma_and_grad
from ifds_planner.ifds import modulate, modulated_flow, obstacle_weights


def one(**kw):
    return ObstacleArrays.from_obstacles([SuperEllipsoid(**kw)])


def run(points, u, obs, rho=1.5, sigma=1.0, theta=0.0, speed=10.0):
    c, a = obs.at(0.0)
    shape = points.shape[:-1] + (len(obs),)
    return modulate(points, u, obs, c, a, np.full(shape, rho), np.full(shape, sigma), np.full(shape, theta), speed)


@pytest.mark.parametrize("exponents,theta", [((1, 1, 1), 0.0), ((2, 2, 1), np.pi), ((1, 2, 2), 0.7)])
def test_no_flow_into_a_static_obstacle_at_its_surface(exponents, theta):
    obs = one(center=[0, 0, 50], semi_axes=[15, 9, 30], exponents=exponents, yaw=0.4)
    c, a = obs.at(0.0)
    s = fibonacci_sphere(400)
    e = np.array(exponents, float)
    body = np.sign(s) * a[0] * np.abs(s) ** (1 / e)
    cy, sy = np.cos(0.4), np.sin(0.4)
    pts = np.stack((cy * body[:, 0] - sy * body[:, 1], sy * body[:, 0] + cy * body[:, 1], body[:, 2]), 1) + c[0]
    u = np.random.default_rng(0).normal(size=pts.shape) * 10
    ubar, g = run(pts, u, obs, theta=theta)
    _, n = gamma_and_grad(pts, obs)
    np.testing.assert_allclose(g[:, 0], 1.0, atol=1e-9)
    assert np.all(np.sum(n[:, 0] * ubar, axis=1) >= -1e-6 * np.linalg.norm(n[:, 0], axis=1))


def test_moving_obstacle_relative_flow_is_tangential_at_the_surface():
    obs = one(center=[0, 0, 0], semi_axes=[10, 10, 10], velocity=[0, 3, 0])
    pts = fibonacci_sphere(200) * 10
    u = np.tile([10.0, 0, 0], (len(pts), 1))
    c, a = obs.at(0.0)
    full = np.ones((len(pts), 1))
    ubar, *_ = modulated_flow(pts, u, obs, c, a, 1.5 * full, full, 0 * full)
    _, n = gamma_and_grad(pts, obs)
    rel = ubar - obs.velocity[0]
    np.testing.assert_allclose(np.sum(n[:, 0] * rel, axis=1), 0.0, atol=1e-9)


def test_far_field_is_the_reference():
    obs = one(center=[0, 0, 0], semi_axes=[5, 5, 5])
    ubar, _ = run(np.array([[5000.0, 300.0, 0.0]]), np.array([[3.0, 4.0, 0.0]]), obs, speed=5.0)
    np.testing.assert_allclose(ubar[0], [3.0, 4.0, 0.0], atol=0.01)


@settings(max_examples=80)
@given(st.floats(-60, 60), st.floats(-60, 60), st.floats(-60, 60), st.floats(0, 6.3), st.floats(0.2, 20))
def test_finite_everywhere(x, y, z, theta, rho):
    obs = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[0, 0, 0], semi_axes=[10, 6, 20], exponents=[2, 1, 2]),
                                         SuperEllipsoid(center=[25, 0, 0], semi_axes=[8, 8, 8], velocity=[0, 1, 0])])
    for p in ([x, y, z], [0, 0, 20], [0, 0, 0], [25, 0, 8]):  # random, pole, centre, pole
        ubar, _ = run(np.array([p], float), np.array([[10.0, 0, 0]]), obs, rho=rho, theta=theta)
        assert np.all(np.isfinite(ubar))
        assert np.linalg.norm(ubar) == pytest.approx(10.0) or np.linalg.norm(ubar) == 0.0


@pytest.mark.parametrize("theta,side", [(0.0, -1), (np.pi, 1)])
def test_uniform_flow_passes_around_a_sphere(theta, side):
    obs = one(center=[0, 0, 0], semi_axes=[10, 10, 10])
    p = np.array([[-60.0, 0.3 * side, 0.0]])
    gmin = np.inf
    for _ in range(150):
        ubar, g = run(p, np.array([[10.0, 0, 0]]), obs, theta=theta)
        p = p + 0.1 * ubar
        gmin = min(gmin, g.min())
    assert gmin > 1.0
    assert p[0, 0] > 40.0  # got past it
    assert np.sign(p[0, 1]) == side  # on the side θ selects (θ = 0: counter-clockwise, to the right)


def test_weights_are_the_full_product():
    g = np.array([[1.5, 3.0, 11.0]])
    d = g[0] - 1
    direct = np.array([np.prod([d[i] / (d[k] + d[i]) for i in range(3) if i != k]) for k in range(3)])
    np.testing.assert_allclose(obstacle_weights(g)[0], direct / direct.sum())
    np.testing.assert_allclose(obstacle_weights(np.array([[2.0, 2.0]])), [[0.5, 0.5]])


@given(st.floats(0.05, 0.95), st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi))
@settings(max_examples=60)
def test_inside_the_margin_the_flow_always_leads_out(depth, bearing, heading):
    # a point inside the (expanded) obstacle, Γ < 1, whatever the reference flow's direction:
    # the modulated flow has an outward normal component (the canonical form would reverse an outward flow)
    obs = one(center=[0, 0, 80], semi_axes=[20, 12, 55], exponents=[1, 1, 2])
    p = np.array([[20 * depth * np.cos(bearing), 12 * depth * np.sin(bearing), 80.0]])
    u = 10.0 * np.array([[np.cos(heading), np.sin(heading), 0.0]])
    ubar, g = run(p, u, obs)
    c, a = obs.at(0.0)
    _, n = gamma_and_grad(p, obs, center=c, axes=a)
    assert g[0, 0] < 1.0
    assert float(n[0, 0] @ ubar[0]) > 0.0
