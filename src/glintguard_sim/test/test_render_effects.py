"""The renderer's real-camera effects, each against what it claims to model."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.ndimage import binary_erosion, median_filter
from skimage.registration import phase_cross_correlation

from glintguard_common.pinhole import water_points
from glintguard_common.vignetting import RadialVignetting
from glintguard_sim.perception.image_shadows import ImagePerception, centreline_poses
from glintguard_sim.perception.render import FULL_SCALE_DN, LIT_WATER_DN, ImageRenderer, RenderConfig
from glintguard_sim.world.scenario import generate

SEED = 131


@pytest.fixture(scope="module")
def scenario():
    return generate("physical", SEED)


@pytest.fixture(scope="module")
def pose(scenario):
    return centreline_poses(scenario, 100.0, 10.0)[12]


def _renderer(scenario, **effects) -> ImageRenderer:
    return ImagePerception(scenario, replace(RenderConfig(), seed=SEED, **effects)).renderer


def test_misregistration_offsets_each_band_but_the_first_by_its_drawn_offset(scenario, pose):
    plain = _renderer(scenario).frame(*pose).image.astype(float)
    shifted = _renderer(scenario, misregistration_px=3.0)
    image = shifted.frame(*pose).image.astype(float)
    np.testing.assert_array_equal(image[..., 0], plain[..., 0])
    lengths = np.linalg.norm(shifted.band_offsets[1:], axis=1)
    assert np.all((lengths >= 1.5) & (lengths <= 3.0))
    for k in range(1, 4):  # the shift that registers band k onto band 0: the wave texture is common to the bands
        for frame, offset in ((plain, np.zeros(2)), (image, shifted.band_offsets[k])):
            log = np.log1p(frame[..., [0, k]])
            measured = phase_cross_correlation(log[..., 0], log[..., 1], upsample_factor=10)[0]
            np.testing.assert_allclose(measured, -offset, atol=0.25)  # sub-pixel


def _interior_water(scenario, renderer: ImageRenderer, pose) -> np.ndarray:
    """The pixels whose 5 × 5 neighbourhood sees only water."""
    t, position, yaw = pose
    xy, _ = water_points(renderer.rays, position, yaw, renderer.camera.config.tilt_rad)
    water = scenario.world.on_water(xy.reshape(-1, 2)).reshape(xy.shape[:2])
    return binary_erosion(water, np.ones((5, 5)))


def test_blur_keeps_the_light_and_mixes_shadow_and_sun_at_the_edges(scenario, pose):
    renderer = _renderer(scenario)
    water = _interior_water(scenario, renderer, pose)
    plain, blurred = renderer.frame(*pose), _renderer(scenario, blur_px=1.0).frame(*pose)
    edge = water[:, 1:] & water[:, :-1] & (plain.truth[:, 1:] != plain.truth[:, :-1])  # a shadow's edge between
    assert edge.sum() > 50
    assert blurred.image.mean() == pytest.approx(plain.image.mean(), rel=0.01)

    def step_across(frame) -> float:
        b = np.log(np.maximum(frame.image.astype(float), 1.0)).mean(axis=-1)
        return float(np.mean(np.abs(np.diff(b, axis=1))[edge]))

    assert step_across(blurred) < 0.7 * step_across(plain)


def test_sparkle_flashes_on_sunlit_water_only(scenario, pose):
    def standing_out(image: np.ndarray) -> np.ndarray:
        b = np.log(np.maximum(image.astype(float), 1.0)).mean(axis=-1)
        return b > median_filter(b, size=5, mode="nearest") + np.log(2.5)

    renderer = _renderer(scenario, sparkle=0.05)
    frame, plain = renderer.frame(*pose), _renderer(scenario).frame(*pose)
    interior = _interior_water(scenario, renderer, pose)
    lit = interior & ~frame.truth & np.all(plain.image < FULL_SCALE_DN, axis=-1)
    assert lit.sum() > 1000 and (interior & frame.truth).sum() > 100
    assert standing_out(plain.image)[lit].mean() < 0.002  # without sparkle hardly a water pixel stands out so
    assert 0.01 < standing_out(frame.image)[lit].mean() < 0.2  # 5 %, more near the glint, fewer when clipped
    assert not standing_out(frame.image)[interior & frame.truth].any()  # a flash needs the direct sun


def test_a_lens_s_vignetting_is_recovered_by_the_flat_field_calibration(scenario):
    lens = dict(vignetting_polynomial=(0.0, 9.4e-5, 0.0, 2.5e-9), vignetting_centre_px=(8.0, -5.0))
    renderer = _renderer(scenario, **lens)
    p = renderer.pinhole
    truth = RadialVignetting((p.cx + 8.0, p.cy - 5.0), lens["vignetting_polynomial"]).response(p.width, p.height)
    fit = RadialVignetting.fit(renderer.flat_frames())
    np.testing.assert_allclose(fit.response(p.width, p.height), truth, rtol=0.01)


def test_auto_exposure_brings_the_frame_to_the_sunlit_level_and_reports_its_exposure(scenario):
    for t, position, yaw in centreline_poses(scenario, 100.0, 100.0):
        plain = _renderer(scenario).frame(t, position, yaw)
        auto = _renderer(scenario, auto_exposure=True).frame(t, position, yaw)
        assert plain.exposure == 1.0 and 0.25 <= auto.exposure <= 4.0
        assert np.median(auto.image / auto.exposure) == pytest.approx(np.median(plain.image), rel=0.03)
        if 0.25 < auto.exposure < 4.0:
            assert np.median(auto.image) == pytest.approx(LIT_WATER_DN, rel=0.03)
