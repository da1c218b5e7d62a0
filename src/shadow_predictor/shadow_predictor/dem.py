"""Terrain on a geographic grid as a ``Raster`` in local metres, and a real DEM to test on.

A DEM published on a latitude/longitude grid (arc-second spacing, as USGS and SRTM tiles) has cells
that are not square on the ground: east–west they shrink with cos(latitude). ``from_geographic``
resamples its rows (linear in latitude) to the east–west spacing at the tile's mean latitude, so the
cells are square, and flips a north-up array so that the row index grows northward (``Raster``).
"""

from __future__ import annotations

import math

import numpy as np

from shadow_predictor.raster import Raster

METRES_PER_DEGREE = 111_320.0  # along a meridian (WGS-84 mean, within 0.5 %)


def from_geographic(elevation: np.ndarray, lat_first: float, lat_last: float, d_lon_deg: float,
                    d_lat_deg: float) -> Raster:
    """``elevation`` (rows × columns) with rows from latitude ``lat_first`` to ``lat_last`` (either way
    round) every ``d_lat_deg`` and columns eastward every ``d_lon_deg``: square cells of the east–west
    spacing, origin (0, 0) at the south-west centre's cell corner."""
    z = np.asarray(elevation, dtype=float)
    if z.ndim != 2 or min(z.shape) < 2 or not np.all(np.isfinite(z)):
        raise ValueError("the DEM must be a finite 2-D grid of at least 2 × 2")
    if not (d_lon_deg > 0 and d_lat_deg > 0 and -90 < lat_first < 90 and -90 < lat_last < 90):
        raise ValueError("grid spacings must be positive and latitudes within (-90, 90)")
    if lat_first > lat_last:  # north-up: the first row is the northernmost
        z = z[::-1]
    cell = d_lon_deg * METRES_PER_DEGREE * math.cos(math.radians(0.5 * (lat_first + lat_last)))
    rows = np.arange(0.0, z.shape[0] - 1 + 1e-9, cell / (d_lat_deg * METRES_PER_DEGREE))
    resampled = np.array([np.interp(rows, np.arange(z.shape[0]), column) for column in z.T]).T
    return Raster(resampled, (0.0, 0.0), cell)


def jacksboro_dem() -> Raster:
    """The 3-arc-second USGS DEM of the Jacksboro fault (Tennessee) that matplotlib ships as sample data:
    ridge-and-valley terrain, 236–1076 m, 428 × 403 cells of 74.5 m after ``from_geographic``."""
    from matplotlib import cbook

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    return from_geographic(d["elevation"], float(d["ymin"]), float(d["ymax"]), float(d["dx"]), float(d["dy"]))
