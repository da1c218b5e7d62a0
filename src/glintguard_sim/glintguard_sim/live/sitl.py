"""Start and stop the real autopilots of ``../shared/sitl`` (ArduPilot Copter SITL, PX4 SITL with SIH).

Where they are: ``$GLINTGUARD_SITL_DIR``, else ``shared/sitl`` beside the repository, else
/work/shared/sitl (the layout of these machines). ``available()`` says which can run here, and why
not. Users who bring their own SITL start it as its project documents (docs/bridge.md) and point
``glintguard fly`` at it.

* ArduPilot: ``run-sitl SCRATCH`` with ``INSTANCE`` (MAVLink TCP 5760 + 10·INSTANCE, several may
  run at once), ``SPEEDUP`` and ``DEFAULTS`` (copter.parm plus our files, e.g. the wind).
* PX4: one instance per machine (fixed UDP ports 14540/14580). Its bin/px4-* module links arrive
  as 3-byte files holding "px4" on these machines (the startup script cannot run them):
  ``px4_dist`` builds a runnable tree of symlinks first, passed to run-sitl as PX4_DIST.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[4]
WIND_PARAMS = "SIM_WIND_SPD {speed}\nSIM_WIND_DIR {direction}\nSIM_WIND_TURB {turbulence}\n"


MACHINE_SITL = Path("/work/shared/sitl")  # where these machines carry them, wherever the clone is


def sitl_dir() -> Path:
    if "GLINTGUARD_SITL_DIR" in os.environ:
        return Path(os.environ["GLINTGUARD_SITL_DIR"])
    beside = REPO.parent / "shared" / "sitl"
    return beside if beside.exists() or not MACHINE_SITL.exists() else MACHINE_SITL


def available() -> dict[str, str]:
    """{autopilot: ""} if it can run here, else {autopilot: the reason it cannot}."""
    root, out = sitl_dir(), {}
    for name, binary in (("ardupilot", "ardupilot/arducopter"), ("px4", "px4/bin/px4")):
        path = root / binary
        out[name] = "" if path.exists() and os.access(path, os.X_OK) else f"no {path} (set GLINTGUARD_SITL_DIR)"
    if not shutil.which("ss"):
        out = {k: v or "the SITL scripts need ss (iproute2)" for k, v in out.items()}
    return out


@dataclass
class Sitl:
    autopilot: str
    url: str  # for glintguard fly --connect
    pid: int
    scratch: Path

    def stop(self) -> None:
        try:
            os.kill(self.pid, signal.SIGTERM)
        except ProcessLookupError:
            return
        for _ in range(50):
            try:
                os.kill(self.pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)
        os.kill(self.pid, signal.SIGKILL)


def _run(script: Path, scratch: Path, env: dict[str, str]) -> int:
    proc = subprocess.run([str(script), str(scratch)], env={**os.environ, **env}, capture_output=True, text=True,
                          timeout=120, check=False)
    found = re.search(r"^PID (\d+)", proc.stdout, re.M)
    if proc.returncode != 0 or not found:
        raise RuntimeError(f"{script} failed ({proc.returncode}): {proc.stdout[-500:]} {proc.stderr[-500:]}")
    return int(found.group(1))


def ardupilot_env(scratch: Path, instance: int = 0, wind: tuple[float, float, float] | None = None,
                  speedup: int = 1, home: tuple[float, float, float] | None = None) -> dict[str, str]:
    """run-sitl's environment, the wind's defaults file written into ``scratch``. Every path in it is
    absolute: the SITL runs in its own directory, and a relative one (a campaign's ``--out out/...``)
    makes ArduPilot panic on its defaults before it sends a heartbeat."""
    scratch.mkdir(parents=True, exist_ok=True)
    defaults = [(sitl_dir() / "ardupilot" / "copter.parm").resolve()]
    if wind is not None:
        defaults.append((scratch / "wind.parm").resolve())
        defaults[-1].write_text(WIND_PARAMS.format(speed=wind[0], direction=wind[1], turbulence=wind[2]))
    env = {"INSTANCE": str(instance), "SPEEDUP": str(speedup), "DEFAULTS": ",".join(map(str, defaults))}
    if home is not None:
        env["HOME_LOC"] = f"{home[0]:.7f},{home[1]:.7f},{home[2]:.2f},0"
    return env


def start_ardupilot(scratch: Path, instance: int = 0, wind: tuple[float, float, float] | None = None,
                    speedup: int = 1, home: tuple[float, float, float] | None = None) -> Sitl:
    """ArduCopter SITL; ``wind`` = (speed m/s, from direction deg, turbulence m/s) in an extra defaults file;
    ``home`` = (lat, lon, altitude AMSL) where it boots (run-sitl's HOME_LOC; default its own, Canberra)."""
    scratch = scratch.resolve()
    env = ardupilot_env(scratch, instance, wind, speedup, home)
    pid = _run(sitl_dir() / "ardupilot" / "run-sitl", scratch, env)
    return Sitl("ardupilot", f"tcp:127.0.0.1:{5760 + 10 * instance}", pid, scratch)


def px4_dist(dest: Path, root: Path) -> Path:
    """``dest``/bin/px4 and ``dest``/etc linked to ``root``'s; every bin/px4-<module> a symlink to px4."""
    (dest / "bin").mkdir(parents=True, exist_ok=True)
    for link, target in [(dest / "bin" / "px4", root / "bin" / "px4"), (dest / "etc", root / "etc")] + [
            (dest / "bin" / f.name, Path("px4") if f.is_symlink() or f.read_bytes()[:16] == b"px4" else f)
            for f in sorted((root / "bin").glob("px4-*"))]:
        link.unlink(missing_ok=True)
        link.symlink_to(target)
    return dest


def start_px4(scratch: Path, home: tuple[float, float, float] | None = None) -> Sitl:
    """PX4 SITL with the SIH quadrotor (airframe 10040); its offboard link comes to udp 14540; ``home`` =
    (lat, lon, altitude AMSL) where SIH starts. The startup script copies PX4_HOME_LAT/LON into SIH_LOC_LAT0/
    LON0, which in PX4 1.15 are integers in 1e-7 degrees (degrees there put the vehicle at 0 N 0 E); SIH has
    no home-altitude variable (SIH_LOC_H0, 32 m by default, stays: the bridge anchors to what PX4 reports)."""
    root = sitl_dir() / "px4"
    scratch = scratch.resolve()
    scratch.mkdir(parents=True, exist_ok=True)
    env = {"PX4_DIST": str(px4_dist(scratch / "dist", root))}
    if home is not None:
        env.update(PX4_HOME_LAT=str(round(home[0] * 1e7)), PX4_HOME_LON=str(round(home[1] * 1e7)))
    pid = _run(root / "run-sitl", scratch, env)
    return Sitl("px4", "udpin:127.0.0.1:14540", pid, scratch)
