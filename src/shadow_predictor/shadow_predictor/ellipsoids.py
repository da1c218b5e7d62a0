"""Shadow masks → super-ellipsoid obstacles (paper §4.1: PCA of each shadow region).

Connected components (8-connectivity, scipy.ndimage) of the mask; per
component, PCA of its cell centres gives the centre, the principal axes (yaw)
and the spreads σ₁ ≥ σ₂. Two horizontal sections |u/a|^{2e} + |v/b|^{2e} ≤ 1
of eq. 3-4 can be fitted: the ellipse (e = 1; a filled one has σ = a/2, so its
semi-axes start at 2σ) and the boxy super-ellipse (e = 2, the paper's
p = q = 2; a filled rectangle has σ = a/√3, so they start at √3σ), the
latter only with ``boxy`` (off by default). Each is scaled up until
``coverage`` of the component's cells lie inside, and the boxy one is kept
where it is ``boxy_gain`` times smaller (a rectangle's is 1.18× smaller;
irregular shapes near 1× keep the ellipse, so that a track is not fed both
in turn). An ellipse around a rectangular shadow (a bank's
tree belt cut by the water's edge) bulges at the middle of its sides: by
6 m into a 24 m channel between two 38 m wide bank shadows, which closed it
with the planner's margin.
A component whose section is more than ``max_area_ratio`` times its own area
(elongated bends, L shapes, merged blobs) is split in two by k-means
(scipy.cluster.vq, fixed seed) and each half is fitted again, up to
``max_depth`` times. The vertical semi-axis spans the flight band.

No component is too small to count: a single 2 m cell of terrain shadow on the water is a shadow
the survey's truth counts, and a floor of 8 m² let the UAV fly into such cells by the bank (a
100 m² floor let it graze 12–52 m² tree-shadow specks). ``min_area_m2`` drops smaller components
for a segmenter whose masks have speckle.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma as gamma_fn

import numpy as np
from scipy import ndimage
from scipy.cluster.vq import kmeans2

from glintguard_common.superellipsoid import SuperEllipsoid
from shadow_predictor.raster import Raster


@dataclass(frozen=True)
class ExtractionConfig:
    min_area_m2: float = 0.0  # smaller components are dropped; 0: none is (module doc)
    coverage: float = 0.98  # fraction of a component's cells inside its section
    max_area_ratio: float = 1.5  # section area / component area above which it is split
    max_depth: int = 3
    boxy: bool = False  # also fit the boxy section (p = q = 2); off: it cost the physical family (docs/history)
    boxy_gain: float = 1.1  # … kept where this much smaller than the ellipse (a rectangle's: 1.18×)
    z_center_m: float = 80.0
    z_semi_axis_m: float = 55.0  # 25–135 m: the 40–120 m flight band with room

    def __post_init__(self) -> None:
        if not 0.5 < self.coverage <= 1.0 or self.max_area_ratio <= 1.0 or self.min_area_m2 < 0 \
                or self.boxy_gain < 1.0:
            raise ValueError("need 0.5 < coverage <= 1, max_area_ratio > 1, min_area_m2 >= 0, boxy_gain >= 1")


def _fit(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """PCA: centre (2,), spreads σ₁ ≥ σ₂ (2,), yaw of the major axis, and the points in that frame."""
    centre = points.mean(axis=0)
    d = points - centre
    cov = d.T @ d / len(points)
    evals, evecs = np.linalg.eigh(cov)  # ascending
    major = evecs[:, 1]
    yaw = float(np.arctan2(major[1], major[0]))
    spread = np.sqrt(np.maximum(evals[::-1], 0.0))
    rot = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])
    q = d @ rot.T
    return centre, spread, yaw, q


BOXY_AREA = 4.0 * gamma_fn(1.25) ** 2 / gamma_fn(1.5)  # of |u/a|^4 + |v/b|^4 ≤ 1, per a·b (4 Γ(1+1/4)²/Γ(1+2/4))


def _grown(axes: np.ndarray, r: np.ndarray, cell: float, coverage: float) -> np.ndarray:
    """Semi-axes scaled up until ``coverage`` of the points (section radii r) lie inside; cells have extent."""
    return axes * max(1.0, float(np.quantile(r, coverage))) + cell / 2.0


def _section(q: np.ndarray, spread: np.ndarray, cell: float, cfg: ExtractionConfig) -> tuple[float, np.ndarray, float]:
    """The section holding ``coverage`` of the points q (PCA frame): (e, semi-axes, area). The ellipse
    starts at 2σ; with ``boxy``, the boxy section (from √3σ) where it is ``boxy_gain`` times smaller."""
    axes = np.maximum(2.0 * spread, cell / 2.0)
    axes = _grown(axes, np.sqrt((q[:, 0] / axes[0]) ** 2 + (q[:, 1] / axes[1]) ** 2), cell, cfg.coverage)
    best = (1.0, axes, np.pi * axes[0] * axes[1])
    if cfg.boxy:
        box = np.maximum(np.sqrt(3.0) * spread, cell / 2.0)
        box = _grown(box, ((q[:, 0] / box[0]) ** 4 + (q[:, 1] / box[1]) ** 4) ** 0.25, cell, cfg.coverage)
        area = BOXY_AREA * box[0] * box[1]
        if area * cfg.boxy_gain < best[2]:
            best = (2.0, box, area)
    return best


def _ellipses(points: np.ndarray, cell: float, cfg: ExtractionConfig, depth: int) -> list[tuple]:
    centre, spread, yaw, q = _fit(points)
    e, axes, area = _section(q, spread, cell, cfg)
    if area / (len(points) * cell * cell) > cfg.max_area_ratio and depth < cfg.max_depth and len(points) >= 8:
        _, labels = kmeans2(points, 2, minit="++", seed=np.random.default_rng(0))
        parts = [points[labels == k] for k in (0, 1)]
        if all(len(p) >= 4 for p in parts):
            return [f for p in parts for f in _ellipses(p, cell, cfg, depth + 1)]
    return [(centre, axes, yaw, e)]


def extract_obstacles(mask: Raster, config: ExtractionConfig | None = None, first_id: int = 0,
                      cache: dict[bytes, list[tuple]] | None = None) -> list[SuperEllipsoid]:
    """Super-ellipsoids (λ = 1, p = q = e of each section) covering the shadow cells of ``mask``.

    ``cache``: the ellipses of each component by its exact cell set, from the previous call; the
    components found again (static terrain shadows) are not fitted again, and it is left holding
    this call's components only. The result is the same with or without it."""
    cfg = config or ExtractionConfig()
    data = np.asarray(mask.data, dtype=bool)
    labels, _ = ndimage.label(data, structure=np.ones((3, 3)))
    xs, ys = mask.centres()
    out: list[SuperEllipsoid] = []
    seen: dict[bytes, list[tuple]] = {}
    for k, found in enumerate(ndimage.find_objects(labels), start=1):
        iy, ix = np.nonzero(labels[found] == k)
        if len(iy) * mask.cell**2 < cfg.min_area_m2:
            continue
        iy, ix = iy + found[0].start, ix + found[1].start
        key = iy.astype(np.int32).tobytes() + ix.astype(np.int32).tobytes()
        fitted = cache.get(key) if cache is not None else None
        if fitted is None:
            fitted = _ellipses(np.column_stack((xs[ix], ys[iy])), mask.cell, cfg, 0)
        seen[key] = fitted
        for centre, axes, yaw, e in fitted:
            out.append(SuperEllipsoid(center=[centre[0], centre[1], cfg.z_center_m],
                                      semi_axes=[axes[0], axes[1], cfg.z_semi_axis_m],
                                      exponents=[e, e, 2.0], yaw=yaw, obstacle_id=first_id + len(out)))
    if cache is not None:
        cache.clear()
        cache.update(seen)
    return out


def classify(mask_sources: dict[str, Raster], obstacles: list[SuperEllipsoid]) -> list[str]:
    """The source with the most shadow cells inside each obstacle's ellipse (ties: first listed)."""
    names = list(mask_sources)
    kinds = []
    for o in obstacles:
        counts = []
        for src in mask_sources.values():
            window, inside = _inside(src, o)
            counts.append(int(np.sum(inside & np.asarray(src.data[window], dtype=bool))))
        kinds.append(names[int(np.argmax(counts))])
    return kinds


def _inside(grid: Raster, o: SuperEllipsoid) -> tuple[tuple[slice, slice], np.ndarray]:
    """The grid window around an obstacle and which of its cell centres lie inside it."""
    r = float(np.hypot(o.semi_axes[0], o.semi_axes[1]))
    ny, nx = grid.shape
    j0, i0 = np.floor((o.center[:2] - r - np.asarray(grid.origin)) / grid.cell).astype(int)
    j1, i1 = np.ceil((o.center[:2] + r - np.asarray(grid.origin)) / grid.cell).astype(int)
    window = (slice(min(max(i0, 0), ny), min(max(i1, 0), ny)), slice(min(max(j0, 0), nx), min(max(j1, 0), nx)))
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs[window[1]], ys[window[0]])
    c, s = np.cos(o.yaw), np.sin(o.yaw)
    dx, dy = gx - o.center[0], gy - o.center[1]
    u, v = (c * dx + s * dy) / o.semi_axes[0], (-s * dx + c * dy) / o.semi_axes[1]
    return window, np.abs(u) ** (2 * o.exponents[0]) + np.abs(v) ** (2 * o.exponents[1]) <= 1.0


def coverage_and_area(mask: Raster, obstacles: list[SuperEllipsoid]) -> tuple[float, float]:
    """(fraction of shadow cells inside the union of the ellipses, union area / shadow area)."""
    inside = np.zeros(mask.shape, dtype=bool)
    for o in obstacles:
        window, cells = _inside(mask, o)
        inside[window] |= cells
    shadow = np.asarray(mask.data, dtype=bool)
    if not shadow.any():
        return 1.0, 0.0
    return float((inside & shadow).sum() / shadow.sum()), float(inside.sum() / shadow.sum())
