"""EKF tracks of shadow obstacles (paper eq. 3-2) with filterpy, Hungarian association.

State x = [c_x, c_y, v_x, v_y, a, b, ȧ, ḃ] (centre, drift velocity, horizontal
semi-axes and their rates), constant-velocity / constant-growth motion f;
measurement z = [c_x, c_y, a, b] from the extracted ellipse, h(x) = H x. The
yaw and the vertical extent are taken from the latest matched measurement.

Association: Mahalanobis distance d² = yᵀ S⁻¹ y of every (track, detection)
pair, gated at the χ²(4) 99 % quantile, solved by scipy's
``linear_sum_assignment``. A detection left outside every gate is then taken
by a track left without one when either's centre lies inside the other's
section (``overlap``): a camera's footprint (and its memory) reveals a shadow
a few metres a frame, faster than any growth the model allows, and a shadow
the gate lost would be born again as a tentative track each frame, unseen by
the planner while it grows in view (a 26 m × 20 m cloud shadow unpublished
for 1.2 s, 15 m ahead). The track is re-anchored on that detection (centre and
extent; its drift velocity kept) and stays confirmed. With it, a new detection
whose centre lies inside a confirmed track's predicted section is a piece of
that shadow, born confirmed with its drift: a large shadow's split into ellipses
changes from frame to frame, and its pieces nearest the UAV were otherwise
tentative, unpublished, while the UAV flew at them. Other tracks are tentative
until ``confirm_hits`` matches, and deleted after ``max_misses`` cycles
without one; ids never repeat. ``observe_drift`` adds a second measurement, of the
velocity alone, to the tracks of the shadows that drift with the clouds: the drift
that ``shadow_predictor.drift`` measures from the camera's frames, which a
footprint cutting the shadow does not bias as it biases the centroid.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

from glintguard_common.superellipsoid import SuperEllipsoid, section_value

H = np.zeros((4, 8))
H[0, 0] = H[1, 1] = H[2, 4] = H[3, 5] = 1.0
H_VELOCITY = np.zeros((2, 8))
H_VELOCITY[0, 2] = H_VELOCITY[1, 3] = 1.0
GATE = float(chi2.ppf(0.99, df=4))


@dataclass(frozen=True)
class TrackerConfig:
    dt: float = 0.1
    position_noise_m: float = 0.5  # measurement σ of the centre
    axis_noise_m: float = 0.5  # measurement σ of a semi-axis
    accel_noise: float = 0.2  # process σ of the drift acceleration [m/s²]
    growth_noise: float = 0.05  # process σ of the growth-rate change [m/s²]
    confirm_hits: int = 3
    max_misses: int = 5
    overlap: bool = True  # the overlap pass and confirmed pieces (module doc); False: the gate alone
    n_sigma: float = 2.0  # predicted extents inflated by n_sigma · position σ

    def __post_init__(self) -> None:
        if min(self.dt, self.position_noise_m, self.axis_noise_m, self.accel_noise, self.growth_noise) <= 0:
            raise ValueError("dt and the noise levels must be positive")


def _transition(dt: float) -> np.ndarray:
    f = np.eye(8)
    f[0, 2] = f[1, 3] = f[4, 6] = f[5, 7] = dt
    return f


def _process_noise(dt: float, accel: float, growth: float) -> np.ndarray:
    """Piecewise-constant white acceleration for the (position, velocity) and (axis, rate) pairs."""
    block = np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
    q = np.zeros((8, 8))
    for (i, j), s in zip(((0, 2), (1, 3), (4, 6), (5, 7)), (accel, accel, growth, growth), strict=True):
        q[np.ix_([i, j], [i, j])] = block * s**2
    return q


@dataclass(frozen=True)
class TrackedObstacle:
    """A confirmed track as the planner sees it, with its kind and state covariance."""

    obstacle: SuperEllipsoid
    kind: str  # e.g. "terrain_shadow", "cloud_shadow", "observed_shadow"
    covariance: np.ndarray  # (8, 8) over [c_x, c_y, v_x, v_y, a, b, ȧ, ḃ], inflated for the horizon


class Track:
    def __init__(self, track_id: int, obs: SuperEllipsoid, cfg: TrackerConfig, kind: str = "shadow") -> None:
        self.id = track_id
        self.kind = kind
        self.hits, self.misses = 1, 0
        self.last = obs
        self.ekf = ExtendedKalmanFilter(dim_x=8, dim_z=4)
        self.ekf.x = np.array([obs.center[0], obs.center[1], 0, 0, obs.semi_axes[0], obs.semi_axes[1], 0, 0.0])
        self.ekf.P = np.diag([cfg.position_noise_m**2] * 2 + [2.0**2] * 2 + [cfg.axis_noise_m**2] * 2 + [0.2**2] * 2)
        self.ekf.R = np.diag([cfg.position_noise_m**2] * 2 + [cfg.axis_noise_m**2] * 2)
        self.ekf.F = _transition(cfg.dt)
        self.ekf.Q = _process_noise(cfg.dt, cfg.accel_noise, cfg.growth_noise)

    def predict(self) -> None:
        self.ekf.predict()

    def update(self, obs: SuperEllipsoid, kind: str) -> None:
        z = np.array([obs.center[0], obs.center[1], obs.semi_axes[0], obs.semi_axes[1]])
        self.ekf.update(z, HJacobian=lambda x: H, Hx=lambda x: H @ x)
        self.last, self.kind, self.hits, self.misses = obs, kind, self.hits + 1, 0

    def observe_velocity(self, velocity: np.ndarray, covariance: np.ndarray) -> None:
        """A measurement of the drift velocity alone, z = [v_x, v_y] with covariance R (the reach's
        cloud drift, ``shadow_predictor.drift``)."""
        self.ekf.update(np.asarray(velocity, dtype=float), HJacobian=lambda x: H_VELOCITY,
                        Hx=lambda x: H_VELOCITY @ x, R=np.asarray(covariance, dtype=float))

    def reanchor(self, obs: SuperEllipsoid, kind: str, cfg: TrackerConfig) -> None:
        """Take a detection outside the gate as this track's: centre and extent restart from it
        (their covariance from the measurement's, growth rate from zero); the drift velocity stays."""
        fresh = Track(self.id, obs, cfg, kind)
        fresh.inherit(self, self.hits + 1)
        self.ekf, self.last, self.kind, self.hits, self.misses = fresh.ekf, obs, kind, fresh.hits, 0

    def inherit(self, parent: Track, hits: int) -> None:
        """A new track that is a piece of ``parent``: confirmed with ``hits``, drifting as the parent does."""
        keep = [2, 3]
        self.ekf.x[keep] = parent.ekf.x[keep]
        self.ekf.P[np.ix_(keep, keep)] = parent.ekf.P[np.ix_(keep, keep)]
        self.hits = hits

    def section(self) -> tuple[np.ndarray, ...]:
        """This track's horizontal section now (``_section``)."""
        x = self.ekf.x
        return _section(x[0], x[1], x[4], x[5], self.last)

    @property
    def velocity(self) -> np.ndarray:
        return self.ekf.x[2:4]


def _section(cx: float, cy: float, a: float, b: float, shape: SuperEllipsoid) -> tuple[np.ndarray, ...]:
    """(centre, semi-axes, exponents, yaw) of a horizontal section, as ``section_value`` takes them:
    centre and semi-axes given, exponents and yaw from ``shape``."""
    return (np.array([cx, cy, 0.0]), np.array([max(a, 0.5), max(b, 0.5), 1.0]), shape.exponents,
            np.array(shape.yaw))


def _inside(section: tuple[np.ndarray, ...], xy: np.ndarray) -> bool:
    """Whether a point lies inside a horizontal section (Track.section)."""
    return bool(section_value(xy, *section) <= 1.0)


class ShadowTracker:
    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self.tracks: list[Track] = []
        self._ids = itertools.count()

    def step(self, detections: list[SuperEllipsoid], kinds: list[str] | None = None) -> list[Track]:
        """One cycle: predict, associate, update, birth and deletion; returns the confirmed tracks.
        ``kinds``: the source of each detection (default "shadow")."""
        kinds = kinds or ["shadow"] * len(detections)
        for track in self.tracks:
            track.predict()
        sections = [t.section() for t in self.tracks]  # predicted, before any update
        cost = self._gated_distances(detections)
        matched_t, matched_d = set(), set()
        if cost.size:
            for i, j in zip(*linear_sum_assignment(cost), strict=True):
                if cost[i, j] < 1e9:
                    self.tracks[i].update(detections[j], kinds[j])
                    matched_t.add(i)
                    matched_d.add(j)
        if self.config.overlap:
            self._reassociate(detections, kinds, sections, matched_t, matched_d)
        for i, track in enumerate(self.tracks):
            if i not in matched_t:
                track.misses += 1
        confirmed = [(t, sec) for t, sec in zip(self.tracks, sections, strict=True)
                     if t.hits >= self.config.confirm_hits] if self.config.overlap else []
        self.tracks = [t for t in self.tracks if t.misses <= self.config.max_misses]
        for j, det in enumerate(detections):
            if j not in matched_d:
                track = Track(next(self._ids), det, self.config, kinds[j])
                parent = next((t for t, sec in confirmed if _inside(sec, det.center[:2])), None)
                if parent is not None:  # a piece of a confirmed shadow (module doc)
                    track.inherit(parent, self.config.confirm_hits)
                self.tracks.append(track)
        return [t for t in self.tracks if t.hits >= self.config.confirm_hits]

    def observe_drift(self, velocity: np.ndarray, covariance: np.ndarray, kinds: tuple[str, ...]) -> None:
        """Every track of one of ``kinds`` measures ``velocity`` as its drift (``Track.observe_velocity``)."""
        for track in self.tracks:
            if track.kind in kinds:
                track.observe_velocity(velocity, covariance)

    def _reassociate(self, detections: list[SuperEllipsoid], kinds: list[str], sections: list[tuple],
                     matched_t: set[int], matched_d: set[int]) -> None:
        """The overlap pass (module doc): the largest unmatched detections first, each to the
        unmatched track with the most hits (then the nearest) that it overlaps."""
        order = sorted(set(range(len(detections))) - matched_d,
                       key=lambda j: -detections[j].semi_axes[0] * detections[j].semi_axes[1])
        for j in order:
            det = detections[j]
            probe = _section(det.center[0], det.center[1], det.semi_axes[0], det.semi_axes[1], det)
            near = [i for i, t in enumerate(self.tracks) if i not in matched_t
                    and (_inside(sections[i], det.center[:2]) or _inside(probe, t.ekf.x[:2]))]
            if near:
                i = min(near, key=lambda i: (-self.tracks[i].hits,
                                             float(np.hypot(*(self.tracks[i].ekf.x[:2] - det.center[:2])))))
                self.tracks[i].reanchor(det, kinds[j], self.config)
                matched_t.add(i)
                matched_d.add(j)

    def _gated_distances(self, detections: list[SuperEllipsoid]) -> np.ndarray:
        """Mahalanobis d² (tracks × detections), 1e9 outside the gate; all pairs at once."""
        if not self.tracks or not detections:
            return np.full((len(self.tracks), len(detections)), 1e9)
        z = np.array([[d.center[0], d.center[1], d.semi_axes[0], d.semi_axes[1]] for d in detections])
        x = np.array([t.ekf.x for t in self.tracks])
        s = np.array([H @ t.ekf.P @ H.T + t.ekf.R for t in self.tracks])  # (T, 4, 4)
        y = z[None, :, :] - (x @ H.T)[:, None, :]  # (T, D, 4)
        d2 = np.einsum("tdi,tij,tdj->td", y, np.linalg.inv(s), y)
        return np.where(d2 <= GATE, d2, 1e9)

    def predicted_obstacles(self, inflate_for_s: float = 0.0) -> list[SuperEllipsoid]:
        return [t.obstacle for t in self.predicted_tracks(inflate_for_s)]

    def predicted_tracks(self, inflate_for_s: float = 0.0) -> list[TrackedObstacle]:
        """Confirmed tracks as obstacles now, with their estimated velocity and growth, the
        extents inflated by n_sigma · the position σ predicted ``inflate_for_s`` ahead, so that a
        planner extrapolating them over its horizon sees a conservative obstacle."""
        out = []
        f = _transition(inflate_for_s)
        q = _process_noise(inflate_for_s, self.config.accel_noise, self.config.growth_noise)
        for t in self.tracks:
            if t.hits < self.config.confirm_hits:
                continue
            x = t.ekf.x
            p = f @ t.ekf.P @ f.T + q
            sigma = float(np.sqrt(max(p[0, 0], p[1, 1])))
            axes = np.maximum(x[4:6], 0.5) + self.config.n_sigma * sigma
            obstacle = SuperEllipsoid(center=[x[0], x[1], t.last.center[2]],
                                      semi_axes=[axes[0], axes[1], t.last.semi_axes[2]],
                                      exponents=t.last.exponents, yaw=t.last.yaw,
                                      velocity=[x[2], x[3], 0.0], growth=[x[6], x[7], 0.0], obstacle_id=t.id)
            out.append(TrackedObstacle(obstacle, t.kind, p))
        return out
