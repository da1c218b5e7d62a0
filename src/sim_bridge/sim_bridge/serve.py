"""``glintguard vehicle-sim``: the vehicle simulator on a real MAVLink link, on the wall clock."""

from __future__ import annotations

import signal
import time
from pathlib import Path

from sim_bridge.link import open_link, receive_all
from sim_bridge.vehicle_sim import VehicleConfig, VehicleSim

TARGET_LOG_HEADER = "t,mode,x_ned,y_ned,z_ned,vx_ned,vy_ned,vz_ned,yaw_ned"


def serve_vehicle(listen: str, flavour: str, config: VehicleConfig | None = None, duration_s: float | None = None,
                  target_log: Path | None = None, key_file: Path | None = None, allow_unsigned: bool = False,
                  system_id: int = 1, log=print) -> None:
    """Run until ``duration_s`` (None: until SIGINT/SIGTERM); log every received position target."""
    conn = open_link(listen, system_id, 1, key_file=key_file, allow_unsigned=allow_unsigned)
    sim = VehicleSim(conn.mav, flavour, config)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    fh = target_log.open("w") if target_log else None
    if fh:
        fh.write(TARGET_LOG_HEADER + "\n")
    log(f"vehicle-sim: {flavour} on {listen}, boot {sim.config.boot_s:.0f} s")
    t0 = time.monotonic()
    last_mode = None
    try:
        while not stop and (duration_s is None or time.monotonic() - t0 < duration_s):
            now = time.monotonic() - t0
            for msg in receive_all(conn):
                sim.handle(msg, now)
                if fh and msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
                    fh.write(f"{now:.4f},{sim.mode},{msg.x:.3f},{msg.y:.3f},{msg.z:.3f},{msg.vx:.3f},{msg.vy:.3f},"
                             f"{msg.vz:.3f},{msg.yaw:.4f}\n")
            sim.step(now)
            if sim.mode != last_mode:
                log(f"vehicle-sim: {now:7.2f} s mode {sim.mode} armed {sim.armed}")
                last_mode = sim.mode
            time.sleep(0.002)
    finally:
        if fh:
            fh.close()
        conn.close()
        log(f"vehicle-sim: stopped at {time.monotonic() - t0:.2f} s")
