"""DFAA altitude guidance: when to descend, to what altitude, and when to climb back.

* Trigger (eq. 3-10): W_eff < τ while the flight is safe (the planner has a
  feasible plan) → active, target H = the altitude whose swath equals
  ``fill`` · W_eff, clamped to [h_min, h_survey] (never above the survey
  altitude, never below the envelope's floor).
* While active the target only moves down (a narrower channel) and never back
  up: a W_eff wandering around τ cannot make the target chatter.
* Release: W_eff > τ + hysteresis for ``release_delay_s`` → inactive, H back
  to the survey altitude.
* The vertical term δu_z = −k_h·h·(h² − H²) (eq. 3-23), saturated at
  ``max_rate``, is evaluated by whoever flies the command
  (``AltitudeCommand.vertical_speed``): the planner, inside its rollouts.

Safe fallbacks (documented behaviour, no exception): W_eff undefined (NaN:
the UAV is not over the river) or an unsafe flight → the current target and
mode are held, no new descent starts. A non-finite or non-positive altitude
is an input error (ValueError).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from glintguard_common.camera import Camera
from glintguard_common.state import AltitudeCommand


@dataclass(frozen=True)
class DfaaConfig:
    threshold_m: float = 30.0  # τ (Table 1)
    hysteresis_m: float = 6.0  # released above τ + this
    release_delay_s: float = 2.0  # ... held this long
    fill: float = 1.0  # swath at H = fill · W_eff
    survey_altitude_m: float = 100.0
    min_altitude_m: float = 40.0  # h_min (Table 1)
    max_altitude_m: float = 120.0  # h_max (Table 1)
    k_h: float = 2e-4  # eq. 3-23 gain [1/(m²·s)]
    max_rate_mps: float = 3.0  # |δu_z| limit (the envelope allows V0·sin θ_max = 3.4 m/s)

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in self.__dict__.values()):
            raise ValueError("DFAA parameters must be finite")
        if self.threshold_m <= 0 or self.hysteresis_m < 0 or self.release_delay_s < 0 or self.fill <= 0:
            raise ValueError("need threshold > 0, hysteresis >= 0, release_delay >= 0, fill > 0")
        if not 0 < self.min_altitude_m <= self.survey_altitude_m <= self.max_altitude_m:
            raise ValueError("need 0 < min_altitude <= survey_altitude <= max_altitude")
        if self.k_h <= 0 or self.max_rate_mps <= 0:
            raise ValueError("k_h and max_rate_mps must be positive")


class AltitudeGuidance:
    """The trigger/target state machine; one ``update`` per DFAA cycle."""

    def __init__(self, camera: Camera, config: DfaaConfig | None = None) -> None:
        self.camera = camera
        self.config = config or DfaaConfig()
        self.active = False
        self.target = self.config.survey_altitude_m
        self._wide_since: float | None = None

    def fit_altitude(self, width_m: float) -> float:
        """Altitude whose nadir swath is ``fill`` · width, within [h_min, h_survey]."""
        c = self.config
        swath_per_m = float(self.camera.footprint_size_m(1.0)[0])
        return min(max(c.fill * width_m / swath_per_m, c.min_altitude_m), c.survey_altitude_m)

    def update(self, t: float, w_eff: float, altitude: float, safe: bool = True) -> AltitudeCommand:
        if not (math.isfinite(altitude) and altitude > 0):
            raise ValueError(f"altitude must be positive and finite, got {altitude}")
        c = self.config
        if math.isfinite(w_eff) and safe:
            if w_eff < c.threshold_m:
                self.target = min(self.target, self.fit_altitude(w_eff)) if self.active else self.fit_altitude(w_eff)
                self.active, self._wide_since = True, None
            elif self.active and w_eff > c.threshold_m + c.hysteresis_m:
                self._wide_since = t if self._wide_since is None else self._wide_since
                if t - self._wide_since >= c.release_delay_s:
                    self.active, self.target, self._wide_since = False, c.survey_altitude_m, None
            else:
                self._wide_since = None
        self.target = min(max(self.target, c.min_altitude_m), c.max_altitude_m)
        return self.command(t, w_eff)

    def command(self, t: float, w_eff: float = math.nan) -> AltitudeCommand:
        """The current target as a command, without updating anything (the hold)."""
        c = self.config
        return AltitudeCommand(t, self.target, self.active, w_eff, float(self.camera.gsd_m(self.target)),
                               c.k_h, c.max_rate_mps)
