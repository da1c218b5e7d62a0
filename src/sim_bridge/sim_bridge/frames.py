"""ENU ↔ NED, the one place where MAVLink's frames meet ours (REP-103 / REP-105).

* positions and velocities: ENU (x east, y north, z up) ↔ NED (x north,
  y east, z down): (x, y, z) → (y, x, −z), its own inverse;
* yaw: ψ_NED = π/2 − ψ_ENU (ENU yaw 0 = east = NED yaw π/2), wrapped to (−π, π];
* attitudes as MAVROS does: q_NED←FRD = q_NED←ENU · q_ENU←FLU · q_FLU←FRD,
  the world frames swapped and the body frame flipped from base_link (FLU) to
  the aircraft frame (FRD). Quaternions are (x, y, z, w), scipy's order.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from glintguard_common.state import wrap_angle

_SWAP = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # ENU ↔ NED (an involution)
_NED_ENU = Rotation.from_matrix(_SWAP)  # a proper rotation: the x–y swap and the z flip each have det −1
_FLU_FRD = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    """(..., 3) ENU vectors → NED (positions or velocities)."""
    v = np.asarray(v, dtype=float)
    return np.stack((v[..., 1], v[..., 0], -v[..., 2]), axis=-1)


ned_to_enu = enu_to_ned  # the swap is its own inverse


def yaw_enu_to_ned(yaw: float | np.ndarray) -> float | np.ndarray:
    return wrap_angle(np.pi / 2 - np.asarray(yaw, dtype=float))


yaw_ned_to_enu = yaw_enu_to_ned  # ψ ↦ π/2 − ψ is its own inverse


def quat_enu_flu_to_ned_frd(q_xyzw: np.ndarray) -> np.ndarray:
    """Attitude of base_link (FLU) in ENU → attitude of the aircraft (FRD) in NED."""
    return (_NED_ENU * Rotation.from_quat(q_xyzw) * _FLU_FRD).as_quat()


def quat_ned_frd_to_enu_flu(q_xyzw: np.ndarray) -> np.ndarray:
    """Attitude of the aircraft (FRD) in NED → attitude of base_link (FLU) in ENU."""
    return (_NED_ENU.inv() * Rotation.from_quat(q_xyzw) * _FLU_FRD.inv()).as_quat()
