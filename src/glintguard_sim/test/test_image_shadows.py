"""Rendered camera images of the physical world and the shadows segmented from them, against the truth."""

from dataclasses import replace

import numpy as np
import pytest

from glintguard_sim.perception.image_shadows import (
    ImagePerception,
    ObservedShadows,
    PredictedShadows,
    centreline_poses,
    survey_iou,
)
from glintguard_sim.perception.render import FULL_SCALE_DN, RenderConfig
from glintguard_sim.world.scenario import generate
from glintguard_sim.world.truth import DEFAULT_SUN
from shadow_predictor.core import ShadowPredictorCore
from shadow_predictor.segmentation import SHADOW

SEED = 130  # the segmentation was tuned on physical seeds 0–9 and reported on 100–119
# a frame every 10 m at 10 m/s (1 s), as in the report: the camera gives 5 per second, and the sunlit
# level the segmenter learns across frames lags a fast change of the light beyond that (2 s: IoU 0.51
# under the thin cloud of 60 % on this seed)


@pytest.fixture(scope="module")
def scenario():
    return generate("physical", SEED)


def test_a_rendered_frame_is_darker_in_shadow_in_every_band_and_brighter_in_glint(scenario):
    renderer = ImagePerception(scenario).renderer
    frames = [renderer.frame(t, p, yaw) for t, p, yaw in centreline_poses(scenario, 100.0, 50.0)]
    image = np.concatenate([f.image.reshape(-1, 4) for f in frames]).astype(float)
    truth = np.concatenate([f.truth.ravel() for f in frames])
    assert image.max() <= FULL_SCALE_DN and truth.mean() > 0.01
    lit = ~truth & (image < FULL_SCALE_DN).all(axis=1)
    ratio = np.median(image[truth], axis=0) / np.median(image[lit], axis=0)
    assert np.all(ratio < 0.7), ratio  # only the skylight is left in a shadow
    assert np.any(image == FULL_SCALE_DN)  # the sun's glint saturates somewhere along the river


@pytest.mark.parametrize("render", [RenderConfig(seed=SEED),
                                    RenderConfig(illumination_drop=0.6, illumination_gradient=0.3, seed=SEED),
                                    RenderConfig(read_noise_dn=12.0, texture=0.12, seed=SEED)],
                         ids=["default", "thin cloud 60 % and a ±30 % gradient", "3x noise"])
def test_shadows_segmented_from_rendered_images_overlap_the_truth(scenario, render):
    score = survey_iou(scenario, render, altitude=100.0, step_m=10.0)
    assert score.true_known > 500  # frames that see shadow, not an empty river
    assert score.iou >= 0.8, score


def test_at_dfaa_s_40_m_floor_the_score_holds(scenario):
    score = survey_iou(scenario, replace(RenderConfig(), seed=SEED), altitude=40.0, step_m=10.0)
    assert score.iou >= 0.8, score


def test_camera_perception_of_an_ellipsoid_family_is_its_truth_in_the_footprint():
    """The narrow family's bank shadows seen by the camera mid-channel: shadow on both sides of the
    centre line and none in the channel, each cell as the truth has it; the predictor keeps the water's."""
    narrow = generate("narrow", 1)
    observed = ObservedShadows(narrow, "camera")
    p = np.append(narrow.river.point_at(0.5 * narrow.river.length), 100.0)
    frame = observed.frame(0.0, p, 0.0)
    mask = frame.like(frame.data == SHADOW)

    def cells(raster):
        gx, gy = np.meshgrid(*raster.centres())
        return np.column_stack((gx[raster.data], gy[raster.data]))

    lateral = narrow.river.project(cells(mask)).lateral
    assert np.any(lateral > 0) and np.any(lateral < 0) and np.all(np.abs(lateral) >= 11.0)
    assert np.all(observed.camera.truth(cells(mask), 0.0))
    predictor = ShadowPredictorCore(observed.grid)
    predictor.observe(frame, 0.0)
    kept = predictor.step(0.0, DEFAULT_SUN).shadow.mask
    proj = narrow.river.project(cells(kept))
    assert 0 < len(proj.s) < len(lateral) and np.all(np.abs(proj.lateral) <= proj.half_width + 1.5)
    with pytest.raises(ValueError, match="physical"):
        ObservedShadows(narrow, "image")


@pytest.mark.parametrize("terrain", [True, False])
def test_with_a_camera_the_predictor_casts_the_dsm_s_terrain_shadows_beyond_the_footprint(terrain):
    """Physical seed 4 at the start, 100 m up: the nadir footprint reaches tens of metres, the river 500 m.
    With the DSM, obstacles lie all along the river where the world's terrain shadow is (their centres
    within one cell of a terrain-shadowed water cell); without, only within the footprint's reach."""
    scenario = generate("physical", 4)
    world = scenario.world
    shadows = PredictedShadows(scenario, "camera", 0.2, 2.0, world.sun, terrain=terrain)
    p = np.array([*scenario.start[:2], 100.0])
    for k in range(4):  # confirm_hits cycles
        shadows.update(0.2 * k, p, 0.0)
    centres = shadows.at(0.6).center[:, :2]
    far = np.linalg.norm(centres - p[:2], axis=1) > 150.0
    if not terrain:
        assert not far.any()
        return
    assert far.sum() >= 5
    ys, xs = np.nonzero(world.terrain)
    cells = np.column_stack((world.water.origin[0] + (xs + 0.5) * world.water.cell,
                             world.water.origin[1] + (ys + 0.5) * world.water.cell))
    nearest = np.min(np.linalg.norm(centres[far, None, :] - cells[None], axis=2), axis=1)
    assert np.all(nearest <= world.water.cell * 1.5)
