"""Sun position against the SPA reference, cast and cloud shadows against geometry."""

import math
import subprocess
import sys
from datetime import UTC, datetime, timedelta, timezone

import numpy as np
import pytest

from glintguard_common.geodesy import GeoPoint
from glintguard_common.river import River
from shadow_predictor.dem import jacksboro_dem
from shadow_predictor.raster import Raster
from shadow_predictor.shadows import (
    Cloud,
    cast_shadows,
    cloud_shadows,
    march_shadows,
    shadows_on_water,
    water_mask,
)
from shadow_predictor.site import SunPlace
from shadow_predictor.sun import SunPosition, sun_position


def test_spa_reference_example():
    # Reda & Andreas (2004), NREL/TP-560-34302, the worked example: 2003-10-17 12:30:30 at UTC−7,
    # 39.742476 N, 105.1786 W, 1830.14 m, 820 mbar, 11 °C → topocentric zenith 50.11162°, azimuth 194.34024°
    when = datetime(2003, 10, 17, 12, 30, 30, tzinfo=timezone(timedelta(hours=-7)))
    sun = sun_position(when, 39.742476, -105.1786, altitude_m=1830.14, pressure_pa=82000.0, temperature_c=11.0)
    assert 90.0 - sun.elevation_deg == pytest.approx(50.11162, abs=1e-4)
    assert sun.azimuth_deg == pytest.approx(194.34024, abs=1e-4)


@pytest.mark.parametrize("lat, lon, utc", [(30.5, 114.3, "2024-07-15T04:00:00"), (-45.0, -170.0, "2025-01-03T23:59:59"),
                                            (64.1, -21.9, "2024-12-21T13:30:00")])
def test_the_spa_module_alone_gives_pvlibs_spa_python(lat, lon, utc):
    import pandas as pd
    import pvlib

    when = datetime.fromisoformat(utc).replace(tzinfo=UTC)
    ref = pvlib.solarposition.spa_python(pd.DatetimeIndex([when]), lat, lon, altitude=25.0)
    sun = sun_position(when, lat, lon, 25.0)
    assert sun.elevation_deg == pytest.approx(float(ref["apparent_elevation"].iloc[0]), abs=1e-9)
    assert sun.azimuth_deg == pytest.approx(float(ref["azimuth"].iloc[0]), abs=1e-9)


def test_the_sun_is_computed_without_pvlibs_package_and_pandas():
    code = ("import sys; from datetime import datetime, UTC; from shadow_predictor.sun import sun_position; "
            "sun_position(datetime(2024, 7, 15, 4, tzinfo=UTC), 30.5, 114.3); "
            "print(sorted({'pandas', 'pvlib'} & {m.split('.')[0] for m in sys.modules}))")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "[]"


def test_sun_rejects_naive_time_and_bad_place():
    with pytest.raises(ValueError):
        sun_position(datetime(2024, 6, 1, 12), 45.0, 7.0)
    with pytest.raises(ValueError):
        sun_position(datetime(2024, 6, 1, 12, tzinfo=UTC), 95.0, 7.0)


def test_direction_enu():
    np.testing.assert_allclose(SunPosition(90.0, 0.0).direction_enu, [1, 0, 0], atol=1e-12)  # east, horizon
    np.testing.assert_allclose(SunPosition(180.0, 45.0).direction_enu, [0, -math.sqrt(0.5), math.sqrt(0.5)],
                               atol=1e-12)


def angle_deg(a: SunPosition, b: SunPosition) -> float:
    return math.degrees(math.acos(min(1.0, float(a.direction_enu @ b.direction_enu))))


@pytest.mark.parametrize("lat, lon, utc", [
    (30.5, 114.3, "2024-07-15T04:07:31"),   # the paper's river near noon
    (23.0, 114.3, "2024-06-21T04:22:45"),   # under the tropic at the solstice: the sun passes 0.5° from the zenith
    (52.4, -1.9, "2024-12-21T08:33:12"),    # a low winter sun
    (-33.9, 18.4, "2024-03-20T04:10:59"),   # the southern hemisphere, 3° above the horizon
])
def test_sun_place_interpolates_within_a_ten_thousandth_of_a_degree_of_pvlib(lat, lon, utc):
    # the interpolated sun against pvlib itself at the same instant, across the minute it falls in
    place = SunPlace(GeoPoint(lat, lon, 10.0))
    start = datetime.fromisoformat(utc).replace(tzinfo=UTC)
    for k in range(0, 120, 7):
        when = start + timedelta(seconds=k + 0.37)
        assert angle_deg(place.sun(when), sun_position(when, lat, lon, 10.0)) < 1e-4


def test_toward_inverts_direction_enu():
    for az, el in ((0.0, 10.0), (90.0, 45.0), (200.0, 80.0), (359.0, 1.0)):
        back = SunPosition.toward(3.0 * SunPosition(az, el).direction_enu)
        assert (back.azimuth_deg, back.elevation_deg) == (pytest.approx(az, abs=1e-9), pytest.approx(el, abs=1e-9))


@pytest.mark.parametrize("elevation", [20.0, 35.0, 60.0])
def test_vertical_wall_casts_h_over_tan_elevation(elevation):
    cell, height = 0.5, 12.0
    z = np.zeros((40, 400))
    z[:, 40] = height  # a north-south wall at x = 20–20.5 m
    dsm = Raster(z, (0.0, 0.0), cell)
    field = cast_shadows(dsm, SunPosition(270.0, elevation))  # sun in the west: shadow to the east
    row = field.mask.data[20]
    east = np.nonzero(row[41:])[0]
    length = (east.max() + 1) * cell if len(east) else 0.0
    assert not field.night
    assert length == pytest.approx(height / math.tan(math.radians(elevation)), abs=cell)
    assert not row[:40].any()  # nothing on the sun's side
    assert np.all(row[41:41 + len(east)])  # contiguous


def test_flat_dsm_casts_no_shadow_and_bad_dsm_is_rejected():
    flat = Raster(np.full((50, 60), 3.0), (10.0, -5.0), 1.0)
    assert not cast_shadows(flat, SunPosition(123.0, 15.0)).mask.data.any()
    bad = np.zeros((5, 5))
    bad[2, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        cast_shadows(Raster(bad, (0.0, 0.0), 1.0), SunPosition(180.0, 30.0))


def test_night_is_all_shadow_and_says_so():
    grid = Raster(np.zeros((10, 10)), (0.0, 0.0), 1.0)
    for field in (cast_shadows(grid, SunPosition(0.0, -5.0)), cloud_shadows(grid, [], SunPosition(0.0, -5.0))):
        assert field.night and field.mask.data.all()


def test_cloud_shadow_is_displaced_h_tan_zenith_away_from_the_sun():
    square = np.array([[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]])
    cloud = Cloud(square, base_height_m=1000.0, velocity=[2.0, 0.0])
    sun = SunPosition(180.0, 60.0)  # due south: the shadow falls north
    shift = 1000.0 * math.tan(math.radians(30.0))
    np.testing.assert_allclose(cloud.shadow_outline(sun, t=5.0).mean(axis=0), [10.0, shift], atol=1e-9)
    grid = Raster(np.zeros((100, 100)), (-50.0, shift - 50.0), 1.0)
    mask = cloud_shadows(grid, [cloud], sun, t=5.0).mask.data
    assert mask.sum() == pytest.approx(400, abs=40)
    xs, ys = grid.centres()
    iy, ix = np.nonzero(mask)
    assert xs[ix].mean() == pytest.approx(10.0, abs=0.6) and ys[iy].mean() == pytest.approx(shift, abs=0.6)


def test_only_shadow_on_water_counts_and_grids_must_match():
    x = np.arange(0.0, 101.0, 2.0)
    river = River(np.stack((x, np.full_like(x, 50.0)), axis=1), np.full(len(x), 10.0))
    grid = Raster(np.zeros((100, 100)), (0.0, 0.0), 1.0)
    water = water_mask(grid, river)
    everything = grid.like(np.ones((100, 100), dtype=bool))
    on_water = shadows_on_water(water, everything).mask.data
    assert on_water.sum() == water.data.sum() == pytest.approx(100 * 20, abs=100)
    with pytest.raises(ValueError, match="mismatched"):
        shadows_on_water(water, Raster(np.ones((50, 50), dtype=bool), (0.0, 0.0), 2.0))


@pytest.mark.parametrize("azimuth, elevation", [(135.0, 10.0), (300.0, 20.0), (225.0, 25.0), (300.0, 30.0)])
def test_real_terrain_shadows_match_a_fine_ray_march(azimuth, elevation):
    """On a real DEM (USGS, the Jacksboro fault ridges matplotlib ships), the sweep agrees with rays
    marched at 1/32 of a cell over the same continuous terrain: IoU ≥ 0.9, the thin ridge shadows of a
    high sun included (the cell-stepping caster this replaced lost about 40 % of their overlap)."""
    dem = jacksboro_dem()
    dsm = Raster(dem.data[:120, 200:320], (0.0, 0.0), dem.cell)  # 9 km of its steepest ridges
    sun = SunPosition(azimuth, elevation)
    swept, marched = cast_shadows(dsm, sun).mask.data, march_shadows(dsm, sun, 32)
    assert marched.sum() >= 20  # the window has shadow at this sun
    assert (swept & marched).sum() / (swept | marched).sum() >= 0.9
