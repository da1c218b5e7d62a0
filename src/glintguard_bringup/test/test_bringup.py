"""Parameter YAML, parameter rules, launch file and packaging of the node suite (no rclpy needed)."""

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from dfaa_altitude.core import DfaaNodeConfig
from glintguard_bringup import parameters_doc
from glintguard_common import node_params
from glintguard_common.params import from_params, load_node_params, to_params
from glintguard_sim.perception.shadow_camera import ShadowCameraConfig
from ifds_planner.core import PlannerNodeConfig
from shadow_predictor.core import PredictorNodeConfig
from shadow_predictor.segmenter import SegmenterNodeConfig
from sim_bridge.runtime import BridgeNodeConfig

BRINGUP = Path(__file__).resolve().parents[1]
SRC = BRINGUP.parent
CONFIGS = {"ifds_planner": PlannerNodeConfig, "dfaa_altitude": DfaaNodeConfig, "sim_bridge": BridgeNodeConfig,
           "shadow_predictor": PredictorNodeConfig, "shadow_camera": ShadowCameraConfig,
           "shadow_segmenter": SegmenterNodeConfig}  # node name → config
# (package, executable, entry function in node.py): the suite's packages are named for their node; the camera
# lives in glintguard_sim, the segmenter beside the predictor
EXECUTABLES = [*[(p, f"{p}_node", "main") for p in ("ifds_planner", "dfaa_altitude", "sim_bridge", "shadow_predictor")],
               ("glintguard_sim", "shadow_camera_node", "main"),
               ("shadow_predictor", "shadow_segmenter_node", "main_segmenter")]
PACKAGES = {pkg for pkg, _, _ in EXECUTABLES}


@pytest.mark.parametrize("node, cls", CONFIGS.items())
def test_each_yaml_is_complete_and_loads_into_its_config(node, cls):
    params = load_node_params(BRINGUP / "config" / f"{node}.yaml", node)
    assert set(params) == set(to_params(cls()))  # every parameter written down, nothing unknown
    assert from_params(cls, params) == cls()  # the shipped values are the documented defaults
    text = (BRINGUP / "config" / f"{node}.yaml").read_text()
    assert not re.search(r"\.inf|\.nan", text, re.I)  # rcl's YAML parser reads plain numbers only
    for spec in node_params.specs(cls()):  # a descriptor range must admit its default, or declaring fails
        assert spec.range is None or spec.range[0] <= spec.default <= spec.range[1], spec


def test_parameters_md_is_generated_and_lists_every_parameter_of_every_node():
    docs = (SRC.parent / "docs" / "parameters.md").read_text()
    assert docs == parameters_doc.markdown(), "docs/parameters.md is stale: run make docs"
    assert set(parameters_doc.CONFIGS) == set(CONFIGS)  # every node of the suite
    for node in CONFIGS:  # each YAML's names (written by hand, loaded by the nodes) under that node's heading
        part = docs.split(f"\n## {node}\n")[1].split("\n## ")[0]
        listed = set(re.findall(r"^\| `([^`]+)` \|", part, re.M))
        assert listed == set(load_node_params(BRINGUP / "config" / f"{node}.yaml", node)), node


def test_in_flight_changes_are_the_dynamic_prefixes_and_nothing_else():
    part = (SRC.parent / "docs" / "parameters.md").read_text().split("\n## ifds_planner\n")[1].split("\n## ")[0]
    in_flight = set(re.findall(r"^\| `([^`]+)` \|[^\n]*\| in flight \|", part, re.M))
    assert in_flight and all(n.startswith("mpc.") for n in in_flight)
    assert in_flight == {n for n in to_params(PlannerNodeConfig()) if n.startswith("mpc.")}


def test_the_camera_mount_is_one_value_in_every_yaml():
    """The bridge's /tf_static mount, the simulated camera's and the segmenter's are the same camera."""
    config = BRINGUP / "config"
    tilts = {load_node_params(config / "sim_bridge.yaml", "sim_bridge")["camera_tilt_rad"],
             load_node_params(config / "shadow_camera.yaml", "shadow_camera")["tilt_rad"],
             load_node_params(config / "shadow_segmenter.yaml", "shadow_segmenter")["segmentation.tilt_rad"]}
    assert len(tilts) == 1, tilts


def test_parameter_rules():
    cfg = PlannerNodeConfig()
    by_name = {s.name: s for s in node_params.specs(cfg, ("mpc.",))}
    assert by_name["envelope.max_altitude"].read_only and not by_name["mpc.w_switch"].read_only
    assert by_name["mpc.horizon"].range == (1, 200)
    new, why = node_params.update(cfg, {"mpc.w_switch": 3.0}, ("mpc.",))
    assert why == "" and new.mpc.w_switch == 3.0
    assert node_params.update(cfg, {"envelope.max_altitude": 500.0}, ("mpc.",))[0] is None  # flight-critical
    new, why = node_params.update(cfg, {"mpc.horizon": 0}, ("mpc.",))
    assert new is None and "horizon" in why
    new, why = node_params.update(cfg, {"mpc.nonsense": 1.0}, ("mpc.",))
    assert new is None and "unknown" in why
    with pytest.raises(ValueError, match="tracker.dt"):
        from_params(PredictorNodeConfig, {"rate_hz": 10.0})


def test_only_node_py_imports_rclpy_and_entry_points_match_the_launch_file():
    for pkg in [*PACKAGES, "glintguard_common", "glintguard_bringup"]:  # bringup's node.py: the one-process suite
        for f in (SRC / pkg / pkg).glob("*.py"):
            imports_rclpy = re.search(r"^\s*(import rclpy|from rclpy)", f.read_text(), re.M)
            assert bool(imports_rclpy) == (f.name == "node.py"), f
    for pkg, exe, entry in EXECUTABLES:
        assert f'"{exe} = {pkg}.node:{entry}"' in (SRC / pkg / "setup.py").read_text()
    launch = (BRINGUP / "launch" / "glintguard.launch.py").read_text()
    tree = ast.parse(launch)
    nodes = next(n.value for n in ast.walk(tree)
                 if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "NODES")
    simulated = [next(n.value for n in ast.walk(tree)
                      if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == name)
                 for name in ("CAMERA", "SEGMENTER")]
    launched = {(e.elts[0].value, e.elts[1].value) for e in [*nodes.elts, *simulated]}
    assert launched == {(p, exe) for p, exe, _ in EXECUTABLES}
    for arg in ("autopilot", "connection_url", "namespace", "use_sim_time", "config_dir", "mission_file",
                "sim_camera", "camera_output", "vehicle", "sun_utc"):
        assert f'"{arg}"' in launch


def test_the_one_process_suite_makes_every_node_of_the_launch():
    """glintguard_suite's table names each node the launch runs, by a create() or node class that its
    node.py defines (read from the sources: importing them needs rclpy)."""
    suite = ast.parse((BRINGUP / "glintguard_bringup" / "node.py").read_text())
    NODES = ast.literal_eval(next(n.value for n in ast.walk(suite)
                                  if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "NODES"))
    assert set(NODES) == set(CONFIGS)
    for name, (module, attr) in NODES.items():
        source = (SRC / module.split(".")[0] / (module.replace(".", "/") + ".py")).read_text()
        assert re.search(rf"^(def|class) {attr}\b", source, re.M), (name, module, attr)
    assert '"glintguard_suite = glintguard_bringup.node:main"' in (BRINGUP / "setup.py").read_text()


def test_the_one_process_parameter_file_gives_each_node_what_the_launch_gives_it(tmp_path):
    """Each node's section, keyed by its full name, holds its YAML's values with the launch's overrides on
    top (later wins), nested as rcl reads them; rcl's own parser loading it is tested under ROS."""
    from glintguard_bringup.params_file import one_process_params, suite_sections

    cfg = BRINGUP / "config"
    sources = {n: [str(cfg / f"{n}.yaml"), {"use_sim_time": True}, {"mission_file": "/m.json"}]
               for n in ("ifds_planner", "sim_bridge")}
    sources["ifds_planner"].append({"mpc.horizon": 7, "envelope.max_speed": 14.5})
    sections = suite_sections(sources, "uav1")
    assert set(sections) == {"/uav1/ifds_planner", "/uav1/sim_bridge"}
    planner = sections["/uav1/ifds_planner"]["ros__parameters"]
    assert planner["mpc"]["horizon"] == 7 and planner["envelope"]["max_speed"] == 14.5
    assert planner["use_sim_time"] is True and planner["mission_file"] == "/m.json"
    yaml_planner = load_node_params(cfg / "ifds_planner.yaml", "ifds_planner")
    flat = to_params(from_params(PlannerNodeConfig, {k: v for k, v in _flatten(planner).items()
                                                      if k != "use_sim_time"}))
    assert flat["survey_altitude"] == yaml_planner["survey_altitude"]
    assert set(suite_sections({"dfaa_altitude": []}, "/")) == {"/dfaa_altitude"}
    written = yaml.safe_load(Path(one_process_params(sources, "/uav1/")).read_text())
    assert written == sections


def _flatten(tree: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in tree.items():
        out.update(_flatten(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def _requirements(text: str) -> dict[str, str]:
    """name (lower case) → the whole requirement, of each requirement line."""
    lines = [line.split("#")[0].strip() for line in text.splitlines()]
    return {re.split(r"[<>=!~ \[]", line)[0].lower(): line.replace(" ", "") for line in lines if line}


def test_every_setup_py_dependency_is_in_the_images_requirements():
    """The container images install requirements.txt, not setup.py: it must hold every dependency, as asked."""
    listed = _requirements((SRC.parent / "requirements.txt").read_text())
    for setup in sorted(SRC.glob("*/setup.py")):
        calls = [n for n in ast.walk(ast.parse(setup.read_text())) if isinstance(n, ast.keyword)]
        needs = next(ast.literal_eval(k.value) for k in calls if k.arg == "install_requires")
        for name, requirement in _requirements("\n".join(needs)).items():
            if name not in PACKAGES | {"glintguard_common", "setuptools"}:
                assert listed.get(name) == requirement, f"{setup.parent.name}: {requirement} not in requirements.txt"
    assert "-r /tmp/requirements.txt" in (SRC.parent / "docker" / "Dockerfile").read_text()


def test_the_compose_suite_launches_with_declared_arguments_and_the_camera_on():
    """Its suite's launch takes only arguments the launch file declares, flies with the simulated camera
    (not blind), every service runs the image it builds, on the host network (DDS on loopback reaches
    the host; the vehicle is at 127.0.0.1). tests/ros/container_image.py has docker-compose check it."""
    compose = yaml.safe_load((SRC.parent / "docker" / "compose.yaml").read_text())
    declared = set(re.findall(r'DeclareLaunchArgument\("(\w+)"',
                              (BRINGUP / "launch" / "glintguard.launch.py").read_text()))
    command = compose["services"]["suite"]["command"]
    given = set(re.findall(r"(\w+):=", command))
    assert given <= declared and {"mission_file", "sim_camera", "sun_utc"} <= given, given - declared
    assert "sim_camera:=${SIM_CAMERA:-true}" in command
    images = {svc.get("image") for svc in compose["services"].values()}
    assert images == {compose["services"]["vehicle"]["image"]} == {"glintguard:jazzy"}
    assert {svc.get("network_mode") for svc in compose["services"].values()} == {"host"}
    assert "127.0.0.1:14540" in compose["services"]["vehicle"]["command"] and "127.0.0.1:14540" in command


def test_versions_agree_between_setup_py_and_package_xml():
    for pkg in [p.name for p in SRC.iterdir() if (p / "package.xml").exists()]:
        xml = re.search(r"<version>(.*)</version>", (SRC / pkg / "package.xml").read_text()).group(1)
        setup = SRC / pkg / "setup.py"
        if setup.exists():
            assert re.search(r'version="([^"]+)"', setup.read_text()).group(1) == xml, pkg


@pytest.mark.live
@pytest.mark.skipif(shutil.which("colcon") is None and not (Path(sys.executable).parent / "colcon").exists(),
                    reason="colcon is not installed (pip install colcon-common-extensions)")
@pytest.mark.skipif(not (SRC.parent / "ros2_ws" / "src").exists(), reason="no ros2_ws beside src/ (inside colcon)")
def test_colcon_builds_the_python_packages_with_ros2_run_entry_points(tmp_path):
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    ws = SRC.parent / "ros2_ws"
    run = subprocess.run([colcon, "--log-base", str(tmp_path / "log"), "build", "--base-paths", str(ws / "src"),
                          "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install"),
                          "--packages-ignore", "glintguard_msgs", "--event-handlers", "console_direct-"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    install = tmp_path / "install"
    for pkg, exe, _ in EXECUTABLES:
        assert (install / pkg / "lib" / pkg / exe).exists(), pkg  # where `ros2 run` looks
    share = install / "glintguard_bringup" / "share" / "glintguard_bringup"
    assert (share / "launch" / "glintguard.launch.py").exists() and (share / "rviz" / "glintguard.rviz").exists()
    assert {p.stem for p in (share / "config").glob("*.yaml")} == set(CONFIGS)


def test_the_cli_flies_with_the_same_yaml(tmp_path):
    from glintguard_sim.flight.closed_loop import SimConfig, sim_config_from_yaml

    assert sim_config_from_yaml(BRINGUP / "config") == SimConfig()  # shipped YAML = the simulation's defaults
    for name in ("ifds_planner", "dfaa_altitude"):
        text = (BRINGUP / "config" / f"{name}.yaml").read_text()
        text = text.replace("horizon: 20", "horizon: 12").replace("threshold_m: 30.0", "threshold_m: 25.0")
        (tmp_path / f"{name}.yaml").write_text(text)
    cfg = sim_config_from_yaml(tmp_path)
    assert cfg.mpc.horizon == 12 and cfg.dfaa_config.guidance.threshold_m == 25.0
    planner = tmp_path / "ifds_planner.yaml"
    planner.write_text(planner.read_text().replace("horizon: 12", "horizon: 0"))
    with pytest.raises(ValueError):
        sim_config_from_yaml(tmp_path)
