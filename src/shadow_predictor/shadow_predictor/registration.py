"""Band-to-band co-registration of a multi-lens multispectral camera's frames (ROS-free).

Each band has its own lens, so its image is offset from the first band's by a few pixels: the lenses'
mounting (fixed) plus their parallax (under a pixel beyond 30 m for a few-centimetre baseline).
Unregistered, a shadow's edge lies at a different place in each band and the mean brightness smears
it over the offsets. Every ``measure_every``-th frame (the first, then once a second at 5 Hz: a rig's
offsets change only with the parallax, as slowly as the altitude), scikit-image's
``phase_cross_correlation`` (sub-pixel, upsampled ×10) measures each band's shift against the first
on their log images; the offset used is the median of the recent measurements, so one frame of
featureless water, whose correlation peak is noise, does not move it. An offset under
``MIN_SHIFT_PX``, below the measurement's resolution, is not applied: resampling would only blur.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from scipy.ndimage import shift
from skimage.registration import phase_cross_correlation

MIN_SHIFT_PX = 0.05


class BandRegistration:
    def __init__(self, window: int = 15, max_offset_px: float = 12.0, measure_every: int = 5) -> None:
        if window < 1 or max_offset_px <= 0 or measure_every < 1:
            raise ValueError("window and measure_every must be >= 1 and max_offset_px > 0")
        self.max_offset_px = max_offset_px
        self.measure_every = measure_every
        self._measured: deque[np.ndarray] = deque(maxlen=window)
        self._frames = 0

    @property
    def offsets(self) -> np.ndarray | None:
        """(bands − 1, 2) shifts (rows, columns) that register bands 1… onto band 0, or None yet."""
        return np.median(np.stack(self._measured), axis=0) if self._measured else None

    def register(self, log_image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measure this frame's shifts (every ``measure_every``-th frame), then return it with every band
        moved by the running offsets, and the pixels (height, width) that every band saw: a band's lens
        sees its own part of the scene, so the strips along the borders that another band shifted in are
        nobody's data."""
        bands = log_image.shape[-1]
        seen = np.ones(log_image.shape[:2], dtype=bool)
        if bands < 2:
            return log_image, seen
        if self._frames % self.measure_every == 0:
            centred = log_image - np.median(log_image, axis=(0, 1))
            measured = np.array([phase_cross_correlation(centred[..., 0], centred[..., k], upsample_factor=10)[0]
                                 for k in range(1, bands)])
            if np.all(np.abs(measured) <= self.max_offset_px):
                self._measured.append(measured)
        self._frames += 1
        offsets = self.offsets
        if offsets is None or np.all(np.abs(offsets) < MIN_SHIFT_PX):
            return log_image, seen
        h, w = seen.shape
        rows, cols = np.arange(h)[:, None], np.arange(w)[None, :]
        for dr, dc in offsets:  # moved[r, c] = band[r − dr, c − dc]
            seen &= (rows - dr >= 0) & (rows - dr <= h - 1) & (cols - dc >= 0) & (cols - dc <= w - 1)
        moved = [log_image[..., 0]] + [shift(log_image[..., k], offsets[k - 1], order=1, mode="nearest")
                                       for k in range(1, bands)]
        return np.stack(moved, axis=-1), seen
