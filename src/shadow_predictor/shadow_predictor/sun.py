"""Sun position from time and place with pvlib's NREL SPA (Reda & Andreas 2004)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime

import numpy as np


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
    import pandas as pd
    import pvlib

    if when.tzinfo is None:
        raise ValueError("the time must be time-zone aware (a naive time is ambiguous)")
    if not (-90.0 <= latitude <= 90.0 and -180.0 <= longitude <= 180.0):
        raise ValueError(f"latitude/longitude out of range: {latitude}, {longitude}")
    pos = pvlib.solarposition.spa_python(pd.DatetimeIndex([when]), latitude, longitude, altitude=altitude_m,
                                         pressure=pressure_pa, temperature=temperature_c)
    return SunPosition(float(pos["azimuth"].iloc[0]), float(pos["apparent_elevation"].iloc[0]))
