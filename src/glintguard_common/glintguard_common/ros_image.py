"""sensor_msgs/Image ⇄ numpy arrays and sensor_msgs/CameraInfo ⇄ ``Pinhole``; no ROS import.

Encodings (sensor_msgs/image_encodings.hpp): mono8, mono16, rgb8, bgr8, rgba8, bgra8, rgb16, bgr16
and the generic ``{8U,8S,16U,16S,32S,32F,64F}C{n}``; ``is_bigendian`` and row padding (``step``)
are honoured. Arrays are (height, width, channels). Built messages go through ``types``, as in
glintguard_common.ros_convert.
"""

from __future__ import annotations

import array
import re

import numpy as np
from scipy.spatial.transform import Rotation

from glintguard_common.pinhole import Pinhole, mount_rotation
from glintguard_common.ros_convert import TypeLookup, header, rclpy_types, transform

_NAMED = {"mono8": ("u1", 1), "mono16": ("u2", 1), "rgb8": ("u1", 3), "bgr8": ("u1", 3), "rgba8": ("u1", 4),
          "bgra8": ("u1", 4), "rgb16": ("u2", 3), "bgr16": ("u2", 3)}
_GENERIC = re.compile(r"^(8U|8S|16U|16S|32S|32F|64F)C([1-9]\d*)$")
_DEPTHS = {"8U": "u1", "8S": "i1", "16U": "u2", "16S": "i2", "32S": "i4", "32F": "f4", "64F": "f8"}
OPTICAL_FRAME = "camera_optical_frame"


def encoding_layout(encoding: str) -> tuple[np.dtype, int]:
    """(element type, channels) of an encoding; ValueError for one this module does not read."""
    if encoding in _NAMED:
        code, n = _NAMED[encoding]
        return np.dtype(code), n
    m = _GENERIC.match(encoding)
    if m is None:
        raise ValueError(f"unsupported image encoding {encoding!r}")
    return np.dtype(_DEPTHS[m.group(1)]), int(m.group(2))


def image_to_array(msg) -> np.ndarray:
    """sensor_msgs/Image → (height, width, channels) array in native byte order (a copy)."""
    dtype, n = encoding_layout(msg.encoding)
    dtype = dtype.newbyteorder(">" if msg.is_bigendian else "<")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    row = w * n * dtype.itemsize
    raw = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, np.ndarray) else msg.data.tobytes(), np.uint8)
    if h < 1 or w < 1 or step < row or raw.size < step * (h - 1) + row:
        raise ValueError(f"image data ({raw.size} bytes) does not hold {h} x {w} x {n} {msg.encoding} at step {step}")
    rows = np.lib.stride_tricks.as_strided(raw, (h, row), (step, 1))
    return np.ascontiguousarray(rows).view(dtype).reshape(h, w, n).astype(dtype.newbyteorder("="))


def array_to_image(image: np.ndarray, t: float, types: TypeLookup, encoding: str,
                   frame_id: str = OPTICAL_FRAME):
    """(height, width[, channels]) array → sensor_msgs/Image (little endian, unpadded rows)."""
    dtype, n = encoding_layout(encoding)
    img = np.asarray(image)
    img = img[..., None] if img.ndim == 2 else img
    if img.ndim != 3 or img.shape[2] != n:
        raise ValueError(f"a {encoding} image has {n} channels, got shape {np.shape(image)}")
    data = np.ascontiguousarray(img, dtype=dtype.newbyteorder("<")).tobytes()
    h, w = img.shape[:2]
    payload = array.array("B", data) if types is rclpy_types else np.frombuffer(data, np.uint8)
    return types("sensor_msgs/msg/Image")(header=header(t, types, frame_id), height=h, width=w, encoding=encoding,
                                          is_bigendian=0, step=w * n * dtype.itemsize, data=payload)


def camera_info_to_pinhole(msg) -> Pinhole:
    """sensor_msgs/CameraInfo → the pinhole of the published image (binning applied). ValueError for a
    distortion model other than plumb_bob (or none) and for a region of interest."""
    if msg.distortion_model not in ("", "plumb_bob") and any(msg.d):
        raise ValueError(f"unsupported distortion model {msg.distortion_model!r}: plumb_bob only")
    roi = msg.roi
    if roi.x_offset or roi.y_offset or (roi.width and roi.width != msg.width) or \
            (roi.height and roi.height != msg.height):
        raise ValueError("camera info with a region of interest is not supported")
    k = np.asarray(msg.k, dtype=float).reshape(3, 3)
    bx, by = max(int(msg.binning_x), 1), max(int(msg.binning_y), 1)
    return Pinhole(int(msg.width) // bx, int(msg.height) // by, k[0, 0] / bx, k[1, 1] / by, k[0, 2] / bx,
                   k[1, 2] / by, tuple(float(v) for v in msg.d))


def pinhole_to_camera_info(cam: Pinhole, t: float, types: TypeLookup, frame_id: str = OPTICAL_FRAME):
    """``Pinhole`` → sensor_msgs/CameraInfo (no binning, identity rectification, P = [K | 0])."""
    k = cam.k
    p = np.hstack((k, np.zeros((3, 1))))
    d = list(cam.distortion) + [0.0] * (5 - len(cam.distortion))
    return types("sensor_msgs/msg/CameraInfo")(
        header=header(t, types, frame_id), height=cam.height, width=cam.width, distortion_model="plumb_bob",
        d=array.array("d", d) if types is rclpy_types else np.array(d), k=k.ravel(), r=np.eye(3).ravel(),
        p=p.ravel())


def camera_mount_transform(t: float, tilt_rad: float, types: TypeLookup, parent: str = "base_link"):
    """base_link → camera_optical_frame (REP-103 optical axes: x right, y down the image, z along the
    view) of the nadir camera pitched ``tilt_rad`` forward (``pinhole.mount_rotation`` at yaw 0: the
    camera is levelled and turns with the body)."""
    return transform(t, parent, OPTICAL_FRAME, (0.0, 0.0, 0.0), Rotation.from_matrix(mount_rotation(0.0, tilt_rad)),
                     types)
