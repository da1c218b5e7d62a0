"""Glint: Fresnel limits, the specular point h·tan θs toward the sun, no glint beyond the field of view."""

import math

import numpy as np
import pytest

from glintguard_common.camera import PAPER_CAMERA
from shadow_predictor.glint import GLINT_HIGH, fresnel_reflectance, glint_fraction, glint_radiance
from shadow_predictor.sun import SunPosition


def test_fresnel_reflectance_limits():
    assert fresnel_reflectance(np.array(1.0)) == pytest.approx(((1.34 - 1) / (1.34 + 1)) ** 2)  # normal incidence
    assert fresnel_reflectance(np.array(0.0)) == pytest.approx(1.0)  # grazing


@pytest.mark.parametrize("azimuth,elevation", [(180.0, 60.0), (90.0, 70.0), (225.0, 75.0)])
def test_specular_point_lies_h_tan_zenith_toward_the_sun(azimuth, elevation):
    h = 100.0
    sun = SunPosition(azimuth, elevation)
    cam = np.array([0.0, 0.0, h])
    x = np.arange(-80.0, 80.0, 0.5)
    gx, gy = np.meshgrid(x, x)
    # a nearly calm sea: the slope density, peaked where the facet is level, dominates the
    # slowly varying Fresnel and geometry factors
    glint = glint_radiance(np.stack((gx, gy), axis=-1), cam, sun, wind_speed=0.1)
    i, j = np.unravel_index(np.argmax(glint), glint.shape)
    toward = sun.direction_enu[:2] / np.linalg.norm(sun.direction_enu[:2])
    expected = toward * h * math.tan(sun.zenith_rad)
    np.testing.assert_allclose([gx[i, j], gy[i, j]], expected, atol=1.0)


def test_no_glint_in_frame_when_the_sun_is_low():
    # half of the paper camera's across-track field of view is 31°; with W = 3 m/s the slope σ ≈ 0.1
    # (6°), so a sun 25° above the horizon (zenith 65° > 2 · (31° + 2σ)) puts the specular region
    # far outside the frame
    sun = SunPosition(180.0, 25.0)
    frac = glint_fraction(PAPER_CAMERA, np.array([0.0, 0.0, 100.0]), 0.0, sun, wind_speed=3.0)
    assert frac == 0.0
    high_sun = SunPosition(180.0, 70.0)
    assert glint_fraction(PAPER_CAMERA, np.array([0.0, 0.0, 100.0]), 0.0, high_sun, 3.0, threshold=GLINT_HIGH) > 0.05


def test_bad_input():
    with pytest.raises(ValueError):
        glint_radiance(np.zeros((1, 2)), np.array([0.0, 0.0, 100.0]), SunPosition(0, 50), wind_speed=-1)
    with pytest.raises(ValueError):
        glint_radiance(np.zeros((1, 2)), np.array([0.0, 0.0, -5.0]), SunPosition(0, 50), wind_speed=2)
    assert np.all(glint_radiance(np.zeros((3, 2)), np.array([0.0, 0.0, 50.0]), SunPosition(0, -3), 2) == 0)
