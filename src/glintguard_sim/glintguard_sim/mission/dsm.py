"""A site's DSM GeoTIFF, in any CRS, resampled onto the mission's grid (rasterio + pyproj).

Each cell centre of the mission grid (ENU metres at the site's origin) goes to WGS 84 through the
mission frame, then into the DSM's own CRS (pyproj), then to a fractional pixel through the file's
affine transform; the height there is the bilinear interpolation of the four pixel centres around it
(scipy's ``map_coordinates``, order 1). No-data pixels and points outside the file are NaN, so
coverage is checked on what the mission needs, not on the file's extent. Heights are the file's
(AMSL for the usual DSMs); ``relative_heights`` makes them heights above the water surface.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer
from pyproj.exceptions import ProjError
from scipy.ndimage import map_coordinates

from glintguard_common.geodesy import LocalFrame
from glintguard_sim.world.schema import MissionError
from shadow_predictor.raster import Raster


def resample_dsm(path: Path, frame: LocalFrame, grid: Raster) -> np.ndarray:
    """Heights of the DSM at the centres of ``grid`` (rows northward); NaN where it has none."""
    import rasterio  # the GeoTIFF reader (GDAL) only where a DSM is used

    try:
        with warnings.catch_warnings():  # a file without georeferencing gets our own one-line error below
            warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
            src = rasterio.open(path)
    except rasterio.errors.RasterioIOError as err:
        raise MissionError(f"{path}: not a readable GeoTIFF ({str(err).splitlines()[0]})") from err
    with src:
        if src.crs is None:
            raise MissionError(f"{path}: the DSM has no CRS (georeference it, e.g. gdal_edit.py -a_srs EPSG:...)")
        band = src.read(1, masked=True).astype(float)
        data = band.filled(np.nan)
        inverse = ~src.transform
        crs = CRS.from_user_input(src.crs.to_wkt())
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    lonlat = frame.to_geodetic(np.column_stack((gx.ravel(), gy.ravel())))
    try:
        fx, fy = Transformer.from_crs(CRS.from_epsg(4326), crs, always_xy=True).transform(lonlat[:, 0], lonlat[:, 1])
    except ProjError as err:  # a local CRS, or one PROJ cannot reach from WGS 84
        raise MissionError(f"{path}: the DSM's CRS cannot be reached from WGS 84 ({str(err).splitlines()[0]})") \
            from err
    col, row = inverse @ (np.asarray(fx), np.asarray(fy))
    # pixel (row, col) covers [row, row+1): its centre is at +0.5
    heights = map_coordinates(data, [np.asarray(row) - 0.5, np.asarray(col) - 0.5], order=1, mode="constant",
                              cval=np.nan, prefilter=False)
    return heights.reshape(grid.shape)


def relative_heights(path: Path, heights: np.ndarray, water: np.ndarray, needed: np.ndarray,
                     surface: float | None = None) -> tuple[np.ndarray, float]:
    """(heights above the water surface ≥ 0, the water surface's altitude): the surface is ``surface``,
    else the median height over the water cells; ``needed`` cells (the water and its banks) must all
    have a height."""
    missing = needed & ~np.isfinite(heights)
    if missing.any():
        share = 100.0 * missing.sum() / max(int(needed.sum()), 1)
        raise MissionError(f"{path}: the DSM does not cover the river ({share:.0f} % of the water and its banks "
                           "have no height)")
    surface = float(np.median(heights[water])) if surface is None else surface
    rel = np.where(np.isfinite(heights), heights - surface, 0.0)
    return np.where(water, 0.0, np.maximum(rel, 0.0)), surface
