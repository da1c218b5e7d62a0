"""What every node does with its parameters, without importing ROS.

The rclpy glue (each package's node.py) passes in rclpy's classes; this module
holds the logic, tested here:

* ``specs``: a node's config dataclass flattened to ROS parameter names
  (``mpc.horizon``), each with its default, a read-only flag (flight-critical
  unless its name starts with one of the node's dynamic prefixes) and a range;
* ``declare``: declares them on a node with descriptors, returns the config
  built from the values the node got (YAML overrides), unknown or bad values
  being errors;
* ``update``: validates a run-time change by rebuilding the config — refused
  if read-only or invalid, with the reason;
* ``qos_profile``: a glintguard_common.topics QoS as an rclpy QoSProfile;
* ``publisher`` / ``subscription``: a node's endpoint on a glintguard_common.topics topic, its QoS
  from there and without rclpy's default QoS event handlers (see ``no_events``);
* ``run``: every node's main (Jazzy's init / spin / shutdown), a Ctrl-C at any instant a clean exit;
  several nodes in one process (the suite's ``one_process:=true``) share one executor.
"""

from __future__ import annotations

import math
import signal
import time
from dataclasses import dataclass
from typing import Any, TypeVar

from glintguard_common import ros_convert as rc
from glintguard_common.params import from_params, to_params
from glintguard_common.topics import QosSpec, Topic

T = TypeVar("T")

# descriptor ranges for the leaves that have natural bounds (the dataclasses check the rest)
RANGES = {"rate_hz": (1.0, 200.0), "cruise_speed": (0.1, 30.0), "max_speed": (0.1, 30.0),
          "min_altitude": (0.0, 500.0), "max_altitude": (1.0, 500.0), "horizon": (1, 200),
          "threshold_m": (1.0, 500.0), "stream_hz": (2.0, 200.0), "safety_margin_m": (0.0, 100.0)}


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Any
    read_only: bool
    range: tuple | None


def specs(config: Any, dynamic: tuple[str, ...] = ()) -> list[ParamSpec]:
    return [ParamSpec(name, value, not name.startswith(dynamic) if dynamic else True,
                      RANGES.get(name.split(".")[-1]) if isinstance(value, (int, float)) and not isinstance(value, bool)
                      else None)
            for name, value in to_params(config).items()]


def declare(node, config: T, descriptor_cls, float_range_cls, int_range_cls, type_cls,
            dynamic: tuple[str, ...] = ()) -> T:
    """Declare ``config``'s parameters on ``node``; the config the node was given. ``type_cls`` is
    rclpy.Parameter.Type: an empty list default is declared as a typed double array."""
    values = {}
    for s in specs(config, dynamic):
        desc = descriptor_cls(description=f"{type(config).__name__}.{s.name} (docs/parameters.md)",
                              read_only=s.read_only)
        if s.range is not None and isinstance(s.default, float):
            desc.floating_point_range = [float_range_cls(from_value=float(s.range[0]), to_value=float(s.range[1]))]
        elif s.range is not None:
            desc.integer_range = [int_range_cls(from_value=int(s.range[0]), to_value=int(s.range[1]), step=1)]
        if isinstance(s.default, (list, tuple)) and not s.default:  # no type to infer from: a double array
            value = node.declare_parameter(s.name, type_cls.DOUBLE_ARRAY, desc).value
            values[s.name] = list(value) if value is not None else []
            continue
        default = list(s.default) if isinstance(s.default, tuple) else s.default
        values[s.name] = node.declare_parameter(s.name, default, desc).value
    return from_params(type(config), values)


def update(config: T, changes: dict[str, Any], dynamic: tuple[str, ...]) -> tuple[T | None, str]:
    """(new config, "") if the changes are allowed and valid, else (None, why)."""
    locked = sorted(n for n in changes if not (dynamic and n.startswith(dynamic)))
    if locked:
        return None, f"read-only (flight-critical) parameter(s): {locked}"
    try:
        return from_params(type(config), {**to_params(config), **changes}), ""
    except (ValueError, TypeError) as err:
        return None, str(err)


def qos_profile(spec: QosSpec, qos):
    """``qos``: the rclpy.qos module."""
    return qos.QoSProfile(
        depth=spec.depth, history=qos.HistoryPolicy.KEEP_LAST,
        reliability=qos.ReliabilityPolicy.RELIABLE if spec.reliable else qos.ReliabilityPolicy.BEST_EFFORT,
        durability=qos.DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else qos.DurabilityPolicy.VOLATILE)


def no_events(callbacks_cls):
    """Event callbacks without rclpy's defaults (``callbacks_cls``: rclpy.event_handler's
    PublisherEventCallbacks or SubscriptionEventCallbacks).

    By default rclpy gives every publisher and subscription two event handlers (incompatible QoS,
    incompatible type) that only log a warning. Each is a waitable that the single-threaded executor
    re-adds to its wait set and checks at every wake-up: with the suite's ~200 wake-ups a second in one
    process they took a fifth of a core. The suite's own endpoints are compatible by construction (one
    QoS per topic, glintguard_common.topics); a peer with incompatible QoS still warns on its side
    (rclpy's and rclcpp's endpoints keep their default handlers), and ``ros2 topic info -v`` shows both."""
    return callbacks_cls(use_default_callbacks=False)


def publisher(node, topic: Topic, rclpy):
    """``node``'s publisher on ``topic`` (``rclpy``: the rclpy module, with qos and event_handler loaded)."""
    return node.create_publisher(rc.rclpy_types(topic.msgtype), topic.name, qos_profile(topic.qos, rclpy.qos),
                                 event_callbacks=no_events(rclpy.event_handler.PublisherEventCallbacks))


def subscription(node, topic: Topic, callback, rclpy, drops: str = "", throttle_s: float = 1.0):
    """``node``'s subscription to ``topic``, ``callback`` taking each message. With ``drops`` (what a message
    is, e.g. "odometry"), a message the callback refuses (ValueError: non-finite, mis-sized, unreadable) is
    dropped with a warning at most every ``throttle_s`` per subscription, instead of ending the node. (rclpy's
    own ``throttle_duration_sec`` is kept per line of code: here one line for every subscription, so a bad
    odometry message would silence the warning of a bad obstacle message that follows it.)"""
    if drops:
        take = callback
        last_warned = [-math.inf]

        def callback(msg) -> None:
            try:
                take(msg)
            except ValueError as err:
                now = time.monotonic()
                if now - last_warned[0] >= throttle_s:
                    last_warned[0] = now
                    node.get_logger().warning(f"{drops} dropped: {err}")

    return node.create_subscription(rc.rclpy_types(topic.msgtype), topic.name, callback,
                                    qos_profile(topic.qos, rclpy.qos),
                                    event_callbacks=no_events(rclpy.event_handler.SubscriptionEventCallbacks))


class SigintFlag:
    """A SIGINT handler that only records the signal, instead of Python's KeyboardInterrupt.

    Installed before ``rclpy.init``: rclpy's own handler, which runs first, shuts the context down
    and wakes the executor, so that spin ends with ExternalShutdownException between callbacks. A
    KeyboardInterrupt instead lands at whatever bytecode runs: inside pybind11's conversion in
    ``take_message`` it came out as RuntimeError("Unable to convert call argument ...") with no
    trace of the interrupt (CI, test_shutdown), inside a compiled cycle as numba's SystemError, and
    inside rclpy's Task constructor as a traceback printed at exit."""

    def __init__(self) -> None:
        self.received = False

    def __call__(self, signum: int, frame: Any) -> None:
        self.received = True

    @classmethod
    def install(cls) -> SigintFlag:
        flag = cls()
        signal.signal(signal.SIGINT, flag)
        return flag


def run(make_nodes, rclpy, args=None) -> None:
    """Init, spin the nodes ``make_nodes`` makes (one factory, or several: the suite in one process,
    one single-threaded executor; each node's ``activate()``, where it has one, is called once all
    exist, so that no constructor starts a thread) until Ctrl-C (SIGINT) or an external shutdown, then destroy them and
    shut down: exit code 0, no traceback. ``rclpy``: the rclpy module."""
    factories = make_nodes if isinstance(make_nodes, (list, tuple)) else [make_nodes]
    sigint = SigintFlag.install()
    rclpy.init(args=args)
    nodes = []
    executor = rclpy.executors.SingleThreadedExecutor()
    try:
        for make in factories:  # a Ctrl-C during a long construction (the kernels' warm-up) is caught too
            nodes.append(make())
            executor.add_node(nodes[-1])
        for node in nodes:  # what runs beside the executor (the bridge's link loop) starts once all exist
            if hasattr(node, "activate"):
                node.activate()
        executor.spin()
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except Exception:
        # whatever a Ctrl-C or a shut-down context breaks on the way out; anything else is a real error
        if not (sigint.received or not rclpy.ok()):
            raise
    finally:
        executor.shutdown(timeout_sec=0)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
