"""W_eff on hand-built layouts: empty river, a channel of known width, moving shadows, bad input."""

import numpy as np
import pytest

from dfaa_altitude.width import WidthConfig, effective_width, widest_run
from glintguard_common.river import River
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid

STRAIGHT = River(np.stack((np.linspace(0, 1000, 501), np.zeros(501)), axis=1), np.full(501, 40.0))
CFG = WidthConfig(sample_spacing_m=1.0)


def _box(x: float, y: float, along: float, across: float, vy: float = 0.0) -> SuperEllipsoid:
    # exponent 8: nearly a rectangle, so its section across the river is ≈ 2·across wide
    return SuperEllipsoid(center=[x, y, 80.0], semi_axes=[along, across, 60.0], exponents=[8.0, 8.0, 1.0],
                          velocity=[0.0, vy, 0.0])


def test_widest_run_counts_the_longest_block():
    clear = np.array([[1, 1, 0, 1, 1, 1, 0], [0, 0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1, 1]], dtype=bool)
    np.testing.assert_array_equal(widest_run(clear), [3, 0, 7])


def test_no_obstacles_gives_the_river_width():
    res = effective_width(STRAIGHT, ObstacleArrays.from_obstacles([]), np.array([100.0, 5.0, 100.0]), CFG)
    assert res.w_eff == pytest.approx(80.0, abs=CFG.sample_spacing_m)
    assert res.stations_s[0] == pytest.approx(100.0) and res.stations_s[-1] == pytest.approx(300.0)


def test_bank_shadows_leave_a_channel_of_known_width():
    # shadows from both banks reaching to ±12 m of the centre line: a 24 m channel
    half_gap, reach = 12.0, 40.0
    obs = [_box(x, s * (half_gap + reach / 2 + 10.0), 30.0, reach / 2 + 10.0) for x in (250.0, 300.0)
           for s in (1.0, -1.0)]
    res = effective_width(STRAIGHT, ObstacleArrays.from_obstacles(obs), np.array([150.0, 0.0, 100.0]), CFG)
    assert res.w_eff == pytest.approx(2 * half_gap, abs=2 * CFG.sample_spacing_m)
    # stations before the shadows still see the whole river
    assert res.widths[0] == pytest.approx(80.0, abs=CFG.sample_spacing_m)


def test_one_shadow_in_the_middle_leaves_the_wider_side():
    obs = ObstacleArrays.from_obstacles([_box(200.0, 10.0, 20.0, 10.0)])  # covers y ∈ [0, 20]
    res = effective_width(STRAIGHT, obs, np.array([100.0, 0.0, 100.0]), CFG)
    assert res.w_eff == pytest.approx(40.0, abs=2 * CFG.sample_spacing_m)  # y ∈ [−40, 0]


def test_shadows_are_taken_where_they_will_be_when_the_uav_arrives():
    # a shadow 100 m ahead drifting across at 2 m/s: it arrives (t = 10 s) 20 m further north
    obs = ObstacleArrays.from_obstacles([_box(200.0, -20.0, 5.0, 20.0, vy=2.0)])  # now y ∈ [−40, 0]
    res = effective_width(STRAIGHT, obs, np.array([100.0, 0.0, 100.0]), WidthConfig(sample_spacing_m=1.0,
                                                                                  cruise_speed=10.0))
    assert res.w_eff == pytest.approx(20.0, abs=2.0)  # at arrival it covers y ∈ [−20, 20]
    static = ObstacleArrays.from_obstacles([_box(200.0, -20.0, 5.0, 20.0)])  # stays on y ∈ [−40, 0]
    assert effective_width(STRAIGHT, static, np.array([100.0, 0.0, 100.0]), CFG).w_eff == pytest.approx(40.0, abs=2.0)


def test_an_invalid_mask_counts_like_a_shadow():
    def glint(points, times):  # the southern half of the river is glinted
        return points[..., 1] < 0.0

    res = effective_width(STRAIGHT, ObstacleArrays.from_obstacles([]), np.array([100.0, 0.0, 100.0]), CFG, glint)
    assert res.w_eff == pytest.approx(40.0, abs=CFG.sample_spacing_m)


def test_undefined_off_the_river_and_bad_positions():
    empty = ObstacleArrays.from_obstacles([])
    assert np.isnan(effective_width(STRAIGHT, empty, np.array([100.0, 60.0, 100.0])).w_eff)
    with pytest.raises(ValueError):
        effective_width(STRAIGHT, empty, np.array([np.nan, 0.0, 100.0]))
    with pytest.raises(ValueError):
        WidthConfig(sample_spacing_m=0.0)


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_width_equals_the_numpy_reference(seed):
    """dfaa_altitude.kernel against width._cross_sections/_blocked: the same stations and widths on random
    problems (curved rivers, rotated, moving and growing obstacles with exponents 1–2, some expanded,
    UAV anywhere along and across the river, on and off it), so compiling changes no altitude command."""
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, 601.0, 3.0)
    river = River(np.stack((x, 40.0 * np.sin(x / rng.uniform(60.0, 150.0))), axis=1),
                  rng.uniform(25.0, 60.0) + 10.0 * np.cos(x / 90.0))
    obs = ObstacleArrays.from_obstacles([SuperEllipsoid(
        center=[rng.uniform(0, 600), rng.uniform(-60, 60), 80.0], semi_axes=[*rng.uniform(3.0, 25.0, 2), 55.0],
        exponents=[*rng.choice([1.0, 1.5, 2.0], 2), 2.0], yaw=rng.uniform(0, np.pi),
        velocity=[*rng.normal(0, 1.0, 2), 0.0], growth=[*rng.uniform(-0.1, 0.1, 2), 0.0], obstacle_id=k)
        for k in range(int(rng.integers(0, 14)))])
    if len(obs) and seed % 2:
        obs = obs.with_margin(6.0)
    reference = WidthConfig(compiled=False)
    blocked = 0
    for s in rng.uniform(0.0, river.length + 10.0, 40):
        position = np.append(river.point_at(s) + rng.normal(0.0, 30.0, 2), 100.0)
        fast, ref = effective_width(river, obs, position), effective_width(river, obs, position, reference)
        np.testing.assert_array_equal(fast.stations_s, ref.stations_s)
        np.testing.assert_array_equal(fast.widths, ref.widths)
        assert np.isnan(fast.w_eff) == np.isnan(ref.w_eff)
        blocked += int(np.sum(ref.widths < 2.0 * river.half_width_at(ref.stations_s) - 4.0))
    assert blocked or len(obs) == 0  # the shadows narrowed some stations
