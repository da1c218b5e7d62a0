"""Camera frames: rendering one (glintguard_sim.perception.render) and segmenting it into an observed mask
(shadow_predictor.segmentation), the paper camera binned by 4 (200 × 150 px, 4 bands) at 100 m over a
physical-family world. Both run every frame, at 5 Hz: the segmenter (onboard) within half the 200 ms
period, the renderer (the simulated camera) within the period."""

import pytest

from glintguard_sim.perception.image_shadows import ImagePerception, centreline_poses
from glintguard_sim.world.scenario import generate


@pytest.fixture(scope="module")
def scene():
    perception = ImagePerception(generate("physical", 102))
    t, position, yaw = centreline_poses(perception.camera.scenario, 100.0, 10.0)[15]
    return perception, t, position, yaw


def test_render_a_frame(benchmark, target, scene):
    perception, t, position, yaw = scene
    frame = benchmark(perception.renderer.frame, t, position, yaw)
    assert frame.image.shape == (150, 200, 4)
    target(0.2)


def test_segment_a_frame(benchmark, target, scene):
    perception, t, position, yaw = scene
    image = perception.renderer.frame(t, position, yaw).image
    r = perception.renderer
    seg = benchmark(perception.core.step, image, r.pinhole, position, yaw, r.sun)  # co-registration included
    assert (seg.frame == 100).any()
    target(0.1)
