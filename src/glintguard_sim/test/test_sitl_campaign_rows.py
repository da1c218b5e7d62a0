"""The SITL campaign's bookkeeping, without a SITL: the files an ArduPilot boot is given, and the rows read
back from flights' folders."""

import json
from pathlib import Path

from glintguard_sim.live import sitl
from glintguard_sim.live.sitl_campaign import Flight, row_from_folder


def test_the_wind_defaults_are_given_by_absolute_path_from_a_relative_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = sitl.ardupilot_env(Path("out/flights/x/sitl"), instance=1, wind=(5.0, 270.0, 2.0))
    defaults = [Path(p) for p in env["DEFAULTS"].split(",")]
    assert len(defaults) == 2 and all(p.is_absolute() for p in defaults)
    assert defaults[0].name == "copter.parm"
    wind = defaults[1].read_text().split()
    assert wind[wind.index("SIM_WIND_SPD") + 1] == "5.0" and wind[wind.index("SIM_WIND_DIR") + 1] == "270.0"
    assert env["INSTANCE"] == "1"
    assert len(sitl.ardupilot_env(Path("calm"))["DEFAULTS"].split(",")) == 1  # calm: copter.parm alone


def _folder(tmp_path: Path, summary: dict) -> Path:
    folder = tmp_path / "flight"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "targets.csv").write_text("t\n")  # no stream: no model error to compute
    return folder


def test_a_row_is_the_flight_it_was_flown_as_even_when_fly_could_not_name_the_autopilot(tmp_path):
    flight = Flight("ardupilot", "wind", 563, "dense")
    row = row_from_folder(flight, _folder(tmp_path, {"autopilot": None, "scenario": "dense", "seed": 563,
                                                     "success": False, "bridge_phase": "failed",
                                                     "reason": "no PX4 or ArduPilot heartbeat"}))
    assert (row["autopilot"], row["condition"], row["seed"], row["scenario"]) == ("ardupilot", "wind", 563, "dense")
    assert row["error"] == "no PX4 or ArduPilot heartbeat" and row["success"] is False


def test_a_flown_mission_is_a_result_not_an_error(tmp_path):
    row = row_from_folder(Flight("px4", "calm", 1), _folder(tmp_path, {"autopilot": "px4", "success": True,
                                                                       "bridge_phase": "hold_mode"}))
    assert "error" not in row and row["success"] is True and row["autopilot"] == "px4"


def test_a_mission_that_failed_after_flying_is_a_failure_kept_not_an_error_to_fly_again(tmp_path):
    row = row_from_folder(Flight("ardupilot", "calm", 2), _folder(tmp_path, {
        "autopilot": "ardupilot", "success": False, "bridge_phase": "failed", "path_length_m": 212.0,
        "reason": "could not set and verify GUID_TIMEOUT"}))
    assert "error" not in row and row["success"] is False
