"""The ``narrow`` family: bank shadows leave a narrow clear channel (DFAA's test, paper §4.3).

The river is 1 km long (the others 540 m), so that a UAV has room to descend
before the channel and to climb back after it at the envelope's climb angle.
Over the middle 40 % of the river, pairs of boxy shadow columns (p = q = 2)
stand on both banks, aligned with the flow, leaving a clear channel of
``channel_m`` metres over the centerline; they barely drift.
"""

from __future__ import annotations

import numpy as np

from glintguard_common.river import River
from glintguard_common.superellipsoid import SuperEllipsoid

NARROW_RIVER_M = 1000.0


def narrow_obstacles(river: River, cruise_speed: float, channel_m: float = 24.0,
                     spacing_m: float = 40.0) -> tuple[SuperEllipsoid, ...]:
    lo, hi = narrow_section(river)
    out: list[SuperEllipsoid] = []
    for s in np.arange(lo, hi + 1e-9, spacing_m):
        c = river.point_at(s)
        i = min(int(np.searchsorted(river.arc_length, s)), len(river.centerline) - 2)
        tan = river.centerline[i + 1] - river.centerline[i]
        tan /= np.linalg.norm(tan)
        normal = np.array([-tan[1], tan[0]])
        across = float(river.half_width_at(s))  # reaches past the bank
        for side in (1.0, -1.0):
            centre = c + side * normal * (channel_m / 2.0 + across)
            out.append(SuperEllipsoid(center=np.append(centre, 80.0), semi_axes=[spacing_m * 0.6, across, 55.0],
                                      exponents=[2.0, 2.0, 2.0], yaw=float(np.arctan2(tan[1], tan[0])),
                                      obstacle_id=len(out)))
    return tuple(out)


def narrow_section(river: River) -> tuple[float, float]:
    """Arc-length span [m] of the narrow channel (where the bank-shadow columns stand)."""
    return 0.3 * river.length, 0.7 * river.length
