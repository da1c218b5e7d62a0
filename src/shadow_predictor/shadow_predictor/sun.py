"""Sun position from time and place with pvlib's NREL SPA (Reda & Andreas 2004).

pvlib's SPA module (``pvlib.spa``, numpy only) is loaded on its own: pvlib's package ``__init__`` imports
every pvlib module, and with them pandas, requests and h5py, 90 MB resident in a node for this one
function. ``sun_position`` calls it as ``pvlib.solarposition.spa_python`` does (pressure in mbar,
refraction 0.5667°, ΔT 67 s, that function's defaults).
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from datetime import datetime
from functools import cache
from pathlib import Path
from types import ModuleType

import numpy as np

DELTA_T_S = 67.0  # TT − UT1, pvlib.solarposition.spa_python's default
REFRACTION_DEG = 0.5667  # the sun's apparent radius + refraction at the horizon, SPA's default


@cache
def pvlib_spa() -> ModuleType:
    """pvlib.spa, executed from pvlib's installed file without pvlib's package (the whole package if that
    module ever needs it)."""
    spec = importlib.util.find_spec("pvlib")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("pvlib is not installed (pip install pvlib)")
    module_spec = importlib.util.spec_from_file_location(
        "shadow_predictor._pvlib_spa", Path(spec.submodule_search_locations[0]) / "spa.py")
    module = importlib.util.module_from_spec(module_spec)
    try:
        module_spec.loader.exec_module(module)
    except ImportError:  # a relative import: it needs its package
        from pvlib import spa as module
    return module


@dataclass(frozen=True)
class SunPosition:
    """Azimuth clockwise from north and apparent (refracted) elevation, in degrees."""

    azimuth_deg: float
    elevation_deg: float

    @property
    def below_horizon(self) -> bool:
        return self.elevation_deg <= 0.0

    @property
    def zenith_rad(self) -> float:
        return math.radians(90.0 - self.elevation_deg)

    @property
    def direction_enu(self) -> np.ndarray:
        """Unit vector from the ground toward the sun in ENU (x east, y north, z up)."""
        az, el = math.radians(self.azimuth_deg), math.radians(self.elevation_deg)
        return np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])

    @classmethod
    def toward(cls, direction_enu: np.ndarray) -> SunPosition:
        """The position whose ``direction_enu`` is ``direction_enu``'s (any length but 0)."""
        x, y, z = np.asarray(direction_enu, dtype=float)
        return cls(math.degrees(math.atan2(x, y)) % 360.0, math.degrees(math.atan2(z, math.hypot(x, y))))


def sun_position(when: datetime, latitude: float, longitude: float, altitude_m: float = 0.0,
                 pressure_pa: float = 101325.0, temperature_c: float = 12.0) -> SunPosition:
    """The sun seen from (latitude, longitude) at the time-zone-aware instant ``when``."""
    if when.tzinfo is None:
        raise ValueError("the time must be time-zone aware (a naive time is ambiguous)")
    if not (-90.0 <= latitude <= 90.0 and -180.0 <= longitude <= 180.0):
        raise ValueError(f"latitude/longitude out of range: {latitude}, {longitude}")
    _, _, apparent_elevation, _, azimuth, _ = pvlib_spa().solar_position(
        np.array([when.timestamp()]), latitude, longitude, altitude_m, pressure_pa / 100.0, temperature_c,
        DELTA_T_S, REFRACTION_DEG, 1)
    return SunPosition(float(azimuth[0]), float(apparent_elevation[0]))
