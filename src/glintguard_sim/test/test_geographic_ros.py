"""The geographic parts of the ROS interfaces, without ROS: NavSatFix and the GeoJSON of the shadows
through the Jazzy typestore (CDR), the ellipsoidal altitude, the predictor on a mission's own DSM,
and the nodes' overrides for a geographic mission."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point, shape

from glintguard_common import ros_convert as rc
from glintguard_common.deployment import node_overrides
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, section_outline, section_value
from glintguard_sim.bags.rosbag import rosbags_types, typestore
from glintguard_sim.mission.build import ImportOptions, build_mission
from glintguard_sim.mission.sources import read_source
from shadow_predictor.core import PredictorNodeConfig, build_predictor_core
from shadow_predictor.geojson import obstacles_geojson
from sim_bridge.link import mavlink
from sim_bridge.telemetry import Telemetry

STORE = typestore()
T = rosbags_types(STORE)
SITE = Path(__file__).resolve().parents[3] / "examples" / "site"


@pytest.fixture(scope="module")
def site_mission(tmp_path_factory):
    mission = build_mission(read_source(SITE / "river.geojson"), ImportOptions(
        "2025-05-20T08:00+08:00", survey_altitude_m=40.0, dsm=SITE / "dsm_utm50n.tif"), log=lambda _line: None)
    path = tmp_path_factory.mktemp("site") / "mission.json"
    mission.save(path)
    return mission, path


def test_navsatfix_carries_the_ellipsoidal_height_or_nan():
    tel = Telemetry("px4")
    enc = mavlink.MAVLink(None)
    tel.update(enc.global_position_int_encode(0, 305000000, 1143000000, 22500, 40000, 0, 0, 0, 0), 0.0)
    assert math.isnan(tel.altitude_ellipsoid)  # no GPS_RAW_INT yet: never AMSL passed off as ellipsoidal
    tel.update(enc.gps_raw_int_encode(0, 3, 305000000, 1143000000, 22500, 80, 120, 0, 0, 10, -9300), 0.1)
    assert tel.altitude_ellipsoid == pytest.approx(22.5 - 31.8)  # alt_ellipsoid − alt = −31.8 m (N at the site)
    msg = rc.navsatfix(tel.latitude, tel.longitude, tel.altitude_ellipsoid, tel.gps_fix_type, 3.5, T)
    back = STORE.deserialize_cdr(STORE.serialize_cdr(msg, "sensor_msgs/msg/NavSatFix"), "sensor_msgs/msg/NavSatFix")
    assert (back.latitude, back.longitude, back.status.status) == pytest.approx((30.5, 114.3, 0))
    assert back.altitude == pytest.approx(-9.3)


@pytest.mark.parametrize("exponents", [(1.0, 1.0), (2.0, 1.0), (2.0, 2.0)])
def test_the_section_outline_lies_on_the_super_ellipse(exponents):
    center, axes, yaw = np.array([10.0, -4.0, 80.0]), np.array([14.0, 6.0, 55.0]), 0.7
    ring = section_outline(center, axes, np.array([*exponents, 2.0]), yaw)
    value = section_value(ring, center, axes, np.array([*exponents, 2.0]), yaw)
    np.testing.assert_allclose(value, 1.0, atol=1e-9)


def test_shadows_geojson_is_wgs84_over_the_site(site_mission):
    mission, _ = site_mission
    obs = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[*mission.start[:2], 80.0], semi_axes=[12, 8, 55],
                                                        exponents=[1, 1, 2], yaw=0.3, obstacle_id=4)])
    text = obstacles_geojson(obs, mission.site.frame, ["terrain_shadow"])
    msg = STORE.deserialize_cdr(STORE.serialize_cdr(rc.string(text, T), "std_msgs/msg/String"), "std_msgs/msg/String")
    feature = json.loads(msg.data)["features"][0]
    poly = shape(feature["geometry"])
    start = mission.site.frame.to_geodetic(mission.start[None, :2])[0]
    assert poly.is_valid and poly.contains(Point(start[0], start[1]))
    assert feature["properties"] == {"id": 4, "kind": "terrain_shadow", "semi_axes_m": [12.0, 8.0]}


def test_the_predictor_casts_the_missions_own_dsm(site_mission):
    mission, path = site_mission
    core = build_predictor_core(PredictorNodeConfig(mission_file=str(path)))
    shadow = core.step(0.0, mission.world.sun).shadow.mask
    xs, ys = shadow.centres()
    gx, gy = np.meshgrid(xs, ys)
    truth = mission.world.in_shadow(np.column_stack((gx.ravel(), gy.ravel())), 0.0).reshape(shadow.shape)
    seen = np.asarray(shadow.data, bool)
    assert np.sum(seen & truth) / np.sum(seen | truth) >= 0.8  # same DSM, another 2 m grid and water rule


def test_a_geographic_mission_leaves_the_frame_to_the_bridge(site_mission):
    mission, path = site_mission
    bridge = node_overrides(str(path), "ardupilot")["sim_bridge"]
    assert bridge["map_origin"] == [0.0, 0.0] and bridge["mission_file"] == str(path)
    lo = mission.river.centerline.min(axis=0)
    assert bridge["bridge.geofence.x_min"] == pytest.approx(lo[0] - 150.0)  # in the map frame
