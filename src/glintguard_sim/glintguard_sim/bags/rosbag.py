"""rosbag2 (MCAP) files and message construction without ROS, through rosbags.

* ``typestore()``: the ROS 2 Jazzy message definitions from rosbags with the
  project's ``.msg`` files (src/glintguard_msgs/msg, or $GLINTGUARD_MSG_DIR)
  parsed and registered, so a syntax error in them fails here.
* ``rosbags_types(store)``: the constructor lookup glintguard_common.ros_convert
  takes; unset fields get their ROS defaults, class constants stay reachable.
* ``BagWriter`` / ``read_bag``: MCAP bags with the QoS of glintguard_common.topics
  recorded explicitly; the files play with ``ros2 bag play`` and open in Foxglove.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import numpy as np
from rosbags.interfaces import Nodetype, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from glintguard_common.topics import QosSpec, Topic

MSG_PACKAGE = "glintguard_msgs"
_DTYPES = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
           "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32, "int64": np.int64,
           "uint64": np.uint64, "float32": np.float32, "float64": np.float64}


def msg_dir() -> Path:
    """Where the project's .msg files are: $GLINTGUARD_MSG_DIR, else the source tree, else the
    installed glintguard_msgs of a sourced ROS 2 workspace (share/glintguard_msgs/msg)."""
    env = os.environ.get("GLINTGUARD_MSG_DIR")
    candidates = [Path(env)] if env else [Path(__file__).resolve().parents[3] / MSG_PACKAGE / "msg",
                                          *(Path(p) / "share" / MSG_PACKAGE / "msg" for p in
                                            os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p)]
    for path in candidates:
        if path.is_dir():
            return path
    raise FileNotFoundError(f"no {MSG_PACKAGE} message directory in {[str(c) for c in candidates]} "
                            "(set GLINTGUARD_MSG_DIR)")


@cache
def typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"{MSG_PACKAGE}/msg/{f.stem}"))
    store.register(types)
    return store


def _default(store, desc):
    kind, spec = desc
    if kind == Nodetype.BASE:
        name = spec[0]
        return "" if name in ("string", "wstring") else (False if name == "bool" else _DTYPES[name](0).item())
    if kind == Nodetype.NAME:
        return _Constructor(store, spec)()
    sub, length = spec
    if sub[0] == Nodetype.BASE and sub[1][0] in _DTYPES:
        return np.zeros(length if kind == Nodetype.ARRAY else 0, dtype=_DTYPES[sub[1][0]])
    return [_default(store, sub) for _ in range(length)] if kind == Nodetype.ARRAY else []


class _Constructor:
    """Builds a rosbags message from keywords, the rest at ROS defaults; constants as attributes."""

    def __init__(self, store, name: str) -> None:
        self.store, self.name, self.cls = store, name, store.types[name]

    def __call__(self, **fields):
        unknown = set(fields) - {n for n, _ in self.store.fielddefs[self.name][1]}
        if unknown:
            raise TypeError(f"{self.name} has no field(s) {sorted(unknown)}")
        defs = self.store.fielddefs[self.name][1]
        values = {n: fields[n] if n in fields else _default(self.store, d) for n, d in defs}
        return self.cls(**values)

    def __getattr__(self, attr: str):
        return getattr(self.cls, attr)


def rosbags_types(store=None):
    store = store or typestore()
    return lambda name: _Constructor(store, name)


def to_qos(spec: QosSpec) -> Qos:
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, spec.depth,
               QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if spec.transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """An MCAP rosbag2 writer keyed by glintguard_common.topics entries."""

    def __init__(self, path: Path, topics: tuple[Topic, ...]) -> None:
        self.store = typestore()
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections = {t.name: (self.writer.add_connection(t.name, t.msgtype, typestore=self.store,
                                                                offered_qos_profiles=[to_qos(t.qos)]), t.msgtype)
                            for t in topics}
        self.count = 0

    def write(self, topic: Topic, t: float, msg) -> None:
        conn, msgtype = self.connections[topic.name]
        self.writer.write(conn, int(round(t * 1e9)), self.store.serialize_cdr(msg, msgtype))
        self.count += 1

    def close(self) -> None:
        self.writer.close()


def read_bag(path: Path, topics: tuple[str, ...] | None = None) -> Iterator[tuple[str, float, object]]:
    """(topic, log time [s], message) in log-time order; only ``topics`` when given."""
    store = typestore()
    with Reader(path) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, stamp, raw in reader.messages(connections=conns):
            yield conn.topic, stamp * 1e-9, store.deserialize_cdr(raw, conn.msgtype)


def bag_qos(path: Path) -> dict[str, list]:
    """The QoS profiles recorded per topic."""
    with Reader(path) as reader:
        return {c.topic: list(c.ext.offered_qos_profiles) for c in reader.connections}
