"""Image shadow segmentation on synthetic frames whose shadow is a known disc on the water."""

import numpy as np
import pytest
from scipy.ndimage import shift

from glintguard_common.pinhole import Pinhole, cos4_falloff, water_points
from glintguard_common.river import River
from glintguard_common.vignetting import RadialVignetting
from shadow_predictor.glint import glint_radiance
from shadow_predictor.raster import Raster
from shadow_predictor.registration import BandRegistration
from shadow_predictor.segmentation import FREE, SHADOW, ImageShadowCore, SegmentationConfig
from shadow_predictor.segmenter import SegmenterNodeConfig, SegmenterNodeCore
from shadow_predictor.sun import SunPosition

CAM = Pinhole(80, 60, 60.0, 60.0, 39.5, 29.5)  # 0.67 m pixels at 40 m: 9 to a 2 m cell
POSE = (np.array([0.0, 0.0, 40.0]), 0.3)
LOW_SUN = SunPosition(180.0, 30.0)  # its glint lies 60° off nadir, outside the image
HIGH_SUN = SunPosition(200.0, 80.0)
WATER = Raster(np.ones((50, 50), dtype=bool), (-50.0, -50.0), 2.0)
CENTRE, RADIUS = np.array([5.0, -3.0]), 8.0
GLINT_DN = 250_000.0


def _ground() -> np.ndarray:
    return water_points(CAM.pixel_rays(), *POSE)[0]


def frame_of(light: float = 1.0, gradient: float = 0.0, shadow: bool = True, noise: float = 0.02,
             sun: SunPosition | None = None, seed: int = 0, falloff: np.ndarray | None = None,
             inside: np.ndarray | None = None) -> np.ndarray:
    """4 bands: sunlit water 1000 DN × light, 40 % of it in the disc's shadow (or the pixels ``inside``),
    a linear gradient of the light across the image, cos⁴ vignetting (or ``falloff``), multiplicative
    noise; with ``sun``, glint outside the shadow: GLINT_DN × Cox–Munk's L_GN (+25 % at the moderate
    flag, saturated near the specular point)."""
    xy = _ground()
    u = np.linspace(-1, 1, CAM.width)[None, :]
    dn = 1000.0 * light * (1 + gradient * u) * (cos4_falloff(CAM.pixel_rays()) if falloff is None else falloff)
    inside = np.linalg.norm(xy - CENTRE, axis=-1) < RADIUS if inside is None else inside
    if shadow:
        dn = np.where(inside, 0.4 * dn, dn)
    if sun is not None:
        dn = np.where(inside, dn, dn + GLINT_DN * glint_radiance(xy, POSE[0], sun, 3.0))
    bands = dn[..., None] * np.array([1.0, 0.8, 0.5, 0.3])
    bands *= np.exp(noise * np.random.default_rng(seed).standard_normal(bands.shape))
    return np.clip(bands, 1, 4095)


def true_cells() -> np.ndarray:
    xs, ys = WATER.centres()
    gx, gy = np.meshgrid(xs, ys)
    return np.hypot(gx - CENTRE[0], gy - CENTRE[1]) < RADIUS


def edge_cells() -> np.ndarray:
    """Cells within one cell diagonal of the disc's rim: partly in, partly out."""
    xs, ys = WATER.centres()
    gx, gy = np.meshgrid(xs, ys)
    return np.abs(np.hypot(gx - CENTRE[0], gy - CENTRE[1]) - RADIUS) < WATER.cell * np.sqrt(0.5)


def segment(core: ImageShadowCore, image: np.ndarray, sun: SunPosition = LOW_SUN):
    """A frame of a camera at a fixed exposure, as its metadata says."""
    return core.step(image, CAM, *POSE, sun, exposure=1.0)


def test_the_disc_is_found_and_only_its_rim_can_differ():
    out = segment(ImageShadowCore(WATER), frame_of()).frame
    known = out >= 0
    assert known.sum() > 400  # the 53 m × 40 m footprint on 2 m cells, less the partial ones
    seen, true = out == SHADOW, true_cells()
    iou = np.sum(seen & true & known) / np.sum((seen | true) & known)
    assert iou > 0.9
    np.testing.assert_array_equal(seen[known & ~edge_cells()], true[known & ~edge_cells()])


@pytest.mark.parametrize("light, gradient", [(0.35, 0.0), (1.0, 0.4), (0.5, -0.4)])
def test_a_global_change_of_the_light_or_a_gradient_across_the_image_changes_nothing(light, gradient):
    # ±40 %: the shadow at the bright side (0.56) is brighter than the sunlit water at the dark one (0.6)
    reference = segment(ImageShadowCore(WATER), frame_of()).frame
    changed = segment(ImageShadowCore(WATER), frame_of(light, gradient)).frame
    core = ~edge_cells() & (reference >= 0)
    np.testing.assert_array_equal(changed[core], reference[core])


def test_sunlit_water_alone_has_no_shadow_and_a_frame_in_shadow_is_all_shadow():
    core = ImageShadowCore(WATER)
    for seed in range(3):
        out = segment(core, frame_of(shadow=False, noise=0.05, seed=seed)).frame
        assert np.all(out[out >= 0] == FREE)
    dimmer = segment(core, frame_of(0.85, shadow=False, seed=4)).frame  # the light fell 15 %: still sunlit
    assert np.all(dimmer[dimmer >= 0] == FREE)
    dark = segment(core, frame_of(0.4, shadow=False, seed=5)).frame  # the whole footprint under a cloud
    assert np.all(dark[dark >= 0] == SHADOW)


def test_under_a_high_sun_the_glint_makes_no_shadow_and_hides_none():
    assert glint_radiance(_ground()[None, 30, 40], POSE[0], HIGH_SUN, 3.0)[0] > 0.02  # saturated mid-image
    core = ImageShadowCore(WATER)
    out = segment(core, frame_of(sun=HIGH_SUN), HIGH_SUN)
    known = out.frame >= 0
    assert np.any(out.glint & true_cells())  # the disc reaches into the glint's cells
    seen, true = out.frame == SHADOW, true_cells()
    np.testing.assert_array_equal(seen[known & ~edge_cells()], true[known & ~edge_cells()])
    clear = segment(core, frame_of(shadow=False, sun=HIGH_SUN, seed=1), HIGH_SUN).frame
    assert np.all(clear[clear >= 0] == FREE)


def test_a_frame_the_glint_flags_whole_is_judged_against_the_recent_sunlit_level():
    """A glint threshold so low that under the high sun every cell is flagged: no statistics cells.
    After a sunlit frame the disc is still found (a shadow has no glint); with no sunlit level yet,
    the frame stays unknown."""
    config = SegmentationConfig(glint_threshold=1e-6)
    blind = segment(ImageShadowCore(WATER, config), frame_of(sun=HIGH_SUN), HIGH_SUN)
    assert np.all(blind.frame == -1)
    core = ImageShadowCore(WATER, config)
    segment(core, frame_of(shadow=False), LOW_SUN)  # the low sun's glint lies off most of the image
    out = segment(core, frame_of(sun=HIGH_SUN, seed=1), HIGH_SUN)
    known = out.frame >= 0
    assert known.sum() > 100 and np.all(out.glint[known])
    seen, true = out.frame == SHADOW, true_cells()
    np.testing.assert_array_equal(seen[known & ~edge_cells()], true[known & ~edge_cells()])


def test_bad_frames_and_settings_are_refused():
    core = ImageShadowCore(WATER)
    with pytest.raises(ValueError):
        core.step(frame_of()[:-1], CAM, *POSE, LOW_SUN)
    with pytest.raises(ValueError):
        core.step(frame_of(), CAM, np.array([0.0, np.nan, 40.0]), 0.3, LOW_SUN)
    with pytest.raises(ValueError, match="non-finite"):
        core.step(np.where(frame_of() > 900, np.nan, frame_of()), CAM, *POSE, LOW_SUN)
    with pytest.raises(ValueError):
        core.step(frame_of(), CAM, np.array([0.0, 0.0, -1.0]), 0.3, LOW_SUN)
    for kw in (dict(min_contrast=0.0), dict(min_cell_pixels=0), dict(saturation_dn=0.0), dict(tilt_rad=2.0)):
        with pytest.raises(ValueError):
            SegmentationConfig(**kw)


def _found_off_the_rim(out: np.ndarray) -> None:
    known = out >= 0
    assert known.sum() > 400
    np.testing.assert_array_equal((out == SHADOW)[known & ~edge_cells()], true_cells()[known & ~edge_cells()])


def test_misregistered_bands_are_measured_and_co_registered():
    offsets = np.array([[2.0, -1.5], [-2.5, 1.0], [1.0, 3.0]])  # rows, columns: 1/4 to 1/3 of a cell
    core = ImageShadowCore(WATER)
    for seed in range(5):
        image = frame_of(seed=seed)
        for k, offset in enumerate(offsets, start=1):
            image[..., k] = shift(image[..., k], offset, order=1, mode="nearest")
        out = segment(core, image).frame
    np.testing.assert_allclose(core.registration.offsets, -offsets, atol=0.25)
    _found_off_the_rim(out)
    _, seen = core.registration.register(np.log(image))  # the border strips some band shifted in are no data
    assert seen[4:-4, 4:-4].all() and not seen[:2].any() and not seen[:, -3:].any()


def test_the_registration_keeps_its_offsets_through_frames_that_measure_nonsense():
    registration = BandRegistration(window=5, max_offset_px=4.0, measure_every=1)
    scene = np.log(frame_of())
    for _ in range(3):
        registration.register(scene)
    registration.register(np.log(frame_of(shadow=False, noise=0.3)))  # featureless: its peak is noise
    np.testing.assert_allclose(registration.offsets, 0.0, atol=0.25)
    with pytest.raises(ValueError):
        BandRegistration(window=0)
    with pytest.raises(ValueError):
        BandRegistration(measure_every=0)


def test_a_wave_facet_s_flash_neither_makes_a_shadow_nor_hides_one():
    rng = np.random.default_rng(7)
    image = frame_of()
    sunlit = ~(np.linalg.norm(_ground() - CENTRE, axis=-1) < RADIUS)
    flash = sunlit & (rng.random(sunlit.shape) < 0.05)
    image[flash] = np.minimum(image[flash] * rng.uniform(4.0, 33.0, (int(flash.sum()), 1)), 4095.0)
    out = segment(ImageShadowCore(WATER), image)
    _found_off_the_rim(out.frame)
    # the flashes' saturated pixels are dropped, not taken for glint: only the glint model's cells are
    np.testing.assert_array_equal(out.glint, segment(ImageShadowCore(WATER), frame_of()).glint)


def test_a_calibrated_flat_field_replaces_cos4():
    lens = RadialVignetting((46.0, 24.0), (0.0, 2.5e-3))  # off-centre: one corner at 30 % of cos⁴
    falloff = lens.response(CAM.width, CAM.height)
    image = frame_of(falloff=falloff)
    calibration = RadialVignetting.fit(frame_of(shadow=False, falloff=falloff, seed=1)[None])
    calibrated = SegmentationConfig(flat_field_polynomial=calibration.polynomial,
                                    flat_field_centre_px=calibration.centre)
    _found_off_the_rim(segment(ImageShadowCore(WATER, calibrated), image).frame)
    assumed = segment(ImageShadowCore(WATER), image).frame  # cos⁴: the dark corners look like shadow
    assert np.sum((assumed == SHADOW) & ~true_cells() & ~edge_cells()) > 10


def test_the_exposure_in_the_metadata_is_divided_out():
    core = ImageShadowCore(WATER)
    segment(core, frame_of(shadow=False))  # learns the sunlit level at exposure 1
    cloud = np.minimum(frame_of(0.4, shadow=False, seed=2) * 2.5, 4095.0)  # auto-exposure: ×2.5 under a cloud
    out = core.step(cloud, CAM, *POSE, LOW_SUN, exposure=2.5).frame
    assert np.all(out[out >= 0] == SHADOW)
    halved = core.step(frame_of(shadow=False, seed=3) * 0.5, CAM, *POSE, LOW_SUN, exposure=0.5).frame
    assert np.all(halved[halved >= 0] == FREE)
    with pytest.raises(ValueError, match="exposure"):
        core.step(frame_of(), CAM, *POSE, LOW_SUN, exposure=0.0)


@pytest.mark.parametrize("measured", [True, False])
def test_without_metadata_the_exposure_is_measured_from_the_last_frame(measured):
    """A shadow's edge sweeps over the footprint, 2 m a frame, then the camera's auto-exposure brings
    the frame, now wholly in shadow, up to ×2.5 in ten frames: as bright as the sunlit water of the
    first. Measured from the overlap with the last frame it stays all shadow; taken as the
    calibration's exposure (the wrong metadata), it turns sunlit."""
    core, x = ImageShadowCore(WATER), _ground()[..., 0]
    sweep = [(x < edge, 1.0) for edge in np.arange(-30.0, 31.0, 2.0)]
    ramp = [(x < np.inf, gain) for gain in np.linspace(1.15, 2.5, 10)]
    for k, (inside, exposure) in enumerate(sweep + ramp):
        image = np.minimum(frame_of(inside=inside, seed=k) * exposure, 4095.0)
        out = core.step(image, CAM, *POSE, LOW_SUN, exposure=None if measured else 1.0).frame
    assert np.all(out[out >= 0] == (SHADOW if measured else FREE))


def test_the_node_core_needs_camera_info_and_a_pose_near_the_frame():
    river = River(np.array([[-60.0, 0.0], [60.0, 0.0]]), np.array([40.0, 40.0]))
    node = SegmenterNodeCore(SegmenterNodeConfig(), river)
    with pytest.raises(ValueError, match="camera info"):
        node.on_image(100.0, frame_of())
    node.on_camera_info(CAM)
    with pytest.raises(ValueError, match="no pose"):
        node.on_image(100.0, frame_of())
    node.on_pose(99.5, *POSE)  # 0.5 s before the frame: too old for 0.3 s
    with pytest.raises(ValueError, match="no pose"):
        node.on_image(100.0, frame_of())
    node.on_pose(99.9, *POSE)
    out = node.on_image(100.0, frame_of()).frame
    assert out.shape == node.core.water.shape and np.any(out == SHADOW)
    assert node.sun(100.0) is node.sun(105.0)  # within sun_refresh_s: not recomputed


def test_a_frame_processed_late_is_projected_from_the_pose_at_its_stamp():
    river = River(np.array([[-60.0, 0.0], [60.0, 0.0]]), np.array([40.0, 40.0]))
    node = SegmenterNodeCore(SegmenterNodeConfig(), river)
    node.on_camera_info(CAM)
    position, yaw = POSE
    node.on_pose(99.95, position - [2.0, 0.0, 0.0], yaw)
    node.on_pose(100.05, position + [2.0, 0.0, 0.0], yaw)
    node.on_pose(100.25, position + [10.0, 0.0, 0.0], yaw)  # heard before the frame's turn came
    expected = ImageShadowCore(node.core.water).step(frame_of(), CAM, position, yaw, node.sun(100.0)).frame
    np.testing.assert_array_equal(node.on_image(100.0, frame_of()).frame, expected)
