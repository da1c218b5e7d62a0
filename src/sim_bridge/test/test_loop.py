"""The bridge's link loop (sim_bridge.runtime.BridgeLoop) on a real UDP socket: the ROS node publishes
from its ``after`` callback, so that callback must see every poll's status while the loop's lock is held,
and ``stop`` must end the thread."""

import threading
import time

import pytest

from sim_bridge.bridge import BridgeStatus
from sim_bridge.runtime import BridgeLoop, BridgeNodeConfig, BridgeRuntime

pytestmark = pytest.mark.live


def test_after_sees_each_poll_under_the_lock_and_stop_ends_the_thread():
    runtime = BridgeRuntime(BridgeNodeConfig("udpin:127.0.0.1:0"), log=lambda _: None)
    seen: list[tuple[BridgeStatus, bool]] = []
    loop = BridgeLoop(runtime, time.monotonic, hz=100.0, after=lambda s: seen.append((s, loop.lock.locked())))
    loop.start()
    try:
        time.sleep(0.3)
    finally:
        loop.stop()
        runtime.close()
    assert seen and all(locked for _, locked in seen)
    assert all(isinstance(s, BridgeStatus) and not s.link_ok for s, _ in seen)  # no vehicle on the other end
    assert not any(t.name == "bridge-loop" for t in threading.enumerate())
    count = len(seen)
    time.sleep(0.05)
    assert len(seen) == count  # nothing runs after stop
