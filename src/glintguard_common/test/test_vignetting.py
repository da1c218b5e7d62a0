"""The radial vignetting model and its flat-field calibration."""

import numpy as np
import pytest

from glintguard_common.pinhole import Pinhole, cos4_falloff
from glintguard_common.vignetting import RadialVignetting

CAM = Pinhole(120, 90, 100.0, 100.0, 59.5, 44.5)
LENS = RadialVignetting((66.0, 40.0), (0.0, 1.5e-4, 0.0, 4e-9))  # off-centre, deeper than cos⁴


def test_an_ideal_lens_s_cos4_is_the_polynomial_two_over_f_squared_and_one_over_f_to_the_fourth():
    # 1/cos⁴θ = (1 + r²/f²)² = 1 + 2r²/f² + r⁴/f⁴ for an undistorted pinhole with fx = fy = f
    f = CAM.fx
    ideal = RadialVignetting((CAM.cx, CAM.cy), (0.0, 2 / f**2, 0.0, 1 / f**4))
    np.testing.assert_allclose(ideal.response(CAM.width, CAM.height), cos4_falloff(CAM.pixel_rays()), rtol=1e-12)


def test_the_calibration_recovers_a_lens_from_noisy_frames_of_a_uniform_source():
    rng = np.random.default_rng(3)
    truth = LENS.response(CAM.width, CAM.height)
    frames = 1800.0 * truth[None, :, :, None] * np.exp(0.05 * rng.standard_normal((12, CAM.height, CAM.width, 4)))
    fit = RadialVignetting.fit(frames)
    assert np.hypot(*np.subtract(fit.centre, LENS.centre)) < 0.5
    np.testing.assert_allclose(fit.response(CAM.width, CAM.height), truth, rtol=0.01)


def test_bad_lenses_are_refused():
    with pytest.raises(ValueError):
        RadialVignetting((0.0, 0.0), (0.0,) * 7)
    with pytest.raises(ValueError):
        RadialVignetting((np.nan, 0.0), (1e-4,))
    with pytest.raises(ValueError, match="not positive"):
        RadialVignetting((0.0, 0.0), (-1e-2,)).response(200, 150)
