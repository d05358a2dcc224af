"""The light barriers of the physical cell: what B1 and B2 decide they see, and when they switch.

Both are bundles of rays that see only the cable (its collision group). B1, the reflex barrier,
gets light back in proportion to the surface's reflectivity, the part of its spot the cable covers,
weighted by how squarely the round cable faces the lens (a diffuse, Lambertian surface sends back
less light where it turns away, so the cable's flanks count less than its front), and a distance
factor (best in the middle of its range, falling off towards the far limit). Its rays only find
the cable: where it crosses the spot follows from the hit point and the surface normal there, and
the covered share is then integrated over the whole spot (`SpotCoverage`), so the light rises and
falls smoothly as the cable passes, not in steps of one ray. B1 switches with hysteresis above a
threshold, through an integrator: the further the light is above
(or below) the threshold, the faster the output switches, so its response time grows as the margin
shrinks, and a pulse shorter than the integration is lost. B2, the one-way barrier, is blocked when
enough of its beam is covered, whatever the colour; it switches after the cell's response time.
Every parameter that is not in the cell file yet is a field with a documented default below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# How much of the emitted infrared a surface sends back, relative to white paper. Assumed, not
# measured: the paper says only that plain white works best and black tape worst.
REFLECTIVITY = {"black_tape": 0.25, "coloured_bundle": 0.55, "white_pvc": 0.9}


@dataclass(frozen=True)
class ReflexOptics:
    """B1's optics and electronics beyond the cell file's offset, alpha, range and response time."""

    reflectivity: dict[str, float] = field(default_factory=lambda: dict(REFLECTIVITY))
    spot_radius_mm: float = 4.0  # the spot where the cable crosses it; the ring of the 7 rays
    reflectivity_spread: float = 0.1  # relative standard deviation from cable to cable
    threshold_on: float = 0.08  # returned light at which the output switches on
    threshold_off: float = 0.07  # ... and off again (hysteresis)
    near_factor: float = 0.7  # distance factor at range_min (1 in the middle of the range)
    far_factor: float = 0.35  # distance factor at range_max; beyond it nothing is seen
    # The response time: a fixed share is the electronics' delay, the rest an integration of the
    # relative margin (light / threshold - 1 when switching on, 1 - light / threshold when
    # switching off) until it reaches `nominal_margin` x that rest of the response time. So the
    # cell's response time is the one for a light twice the threshold (or none at all).
    fixed_share: float = 0.3
    nominal_margin: float = 0.5
    jitter: float = 0.15  # relative standard deviation of the integration, drawn per switch


@dataclass(frozen=True)
class OneWayOptics:
    """B2's beam: a few parallel rays across the jaws, spread along the feed direction."""

    beam_diameter_mm: float = 1.6
    rays: int = 5
    blocked_share_on: float = 0.5  # blocked when at least this share of the rays is covered
    blocked_share_off: float = 0.3  # clear again below this share


def distance_factor(d_mm: float, range_min: float, range_max: float, optics: ReflexOptics) -> float:
    """B1's sensitivity at distance `d_mm` along its axis: 1 mid-range, lower towards the limits."""
    if not range_min <= d_mm <= range_max:
        return 0.0
    middle = (range_min + range_max) / 2
    if d_mm >= middle:
        u, edge = (d_mm - middle) / (range_max - middle), optics.far_factor
    else:
        u, edge = (middle - d_mm) / (middle - range_min), optics.near_factor
    return 1.0 - (1.0 - edge) * u * u


@dataclass
class Switch:
    """One switching of a barrier's output: at `time_s` (after its response time) to `value`."""

    time_s: float
    value: bool


class ReflexSwitching:
    """B1's output from its returned light, sampled every physics step."""

    def __init__(self, optics: ReflexOptics, response_time_s: float, rng: np.random.Generator):
        self.optics = optics
        self.response_time_s = response_time_s
        self.rng = rng
        self.on = False
        self._charge = 0.0
        self._goal = self._draw_goal()

    def _draw_goal(self) -> float:
        o = self.optics
        spread = max(0.2, 1.0 + o.jitter * float(self.rng.standard_normal()))
        return (1.0 - o.fixed_share) * self.response_time_s * o.nominal_margin * spread

    def sample(self, time_s: float, dt_s: float, light: float) -> Switch | None:
        """The light over the step ending at `time_s`; the switching it causes, if any."""
        o = self.optics
        if self.on:
            margin = 1.0 - light / o.threshold_off if light < o.threshold_off else 0.0
        else:
            margin = light / o.threshold_on - 1.0 if light > o.threshold_on else 0.0
        if margin <= 0.0:
            self._charge = 0.0  # the signal went back over the threshold: start again
            return None
        before = self._charge
        self._charge += margin * dt_s
        if self._charge < self._goal:
            return None
        crossed = time_s - dt_s + (self._goal - before) / margin
        self.on = not self.on
        self._charge = 0.0
        self._goal = self._draw_goal()
        return Switch(crossed + o.fixed_share * self.response_time_s, self.on)


class OneWaySwitching:
    """B2's output from the share of its beam that is covered."""

    def __init__(self, optics: OneWayOptics, response_time_s: float):
        self.optics = optics
        self.response_time_s = response_time_s
        self.on = False

    def sample(self, time_s: float, covered: float) -> Switch | None:
        """The covered share at `time_s`; the switching it causes, if any."""
        o = self.optics
        if not self.on and covered >= o.blocked_share_on:
            self.on = True
        elif self.on and covered < o.blocked_share_off:
            self.on = False
        else:
            return None
        return Switch(time_s + self.response_time_s, self.on)


def reflex_bundle(spot_radius_mm: float, sight: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The 7 ray offsets (mm) of B1's bundle: the axis and a ring of 6 across the line of sight."""
    side = np.cross(sight, up)
    side /= np.linalg.norm(side)
    lift = np.cross(side, sight)
    ring = [
        spot_radius_mm * (math.cos(k * math.pi / 3) * side + math.sin(k * math.pi / 3) * lift)
        for k in range(6)
    ]
    return np.array([np.zeros(3), *ring])


class SpotCoverage:
    """The share of B1's light a round cable of `diameter_mm` sends back from a uniform spot of
    `spot_radius_mm` when its axis passes `offset_mm` beside the spot's centre: the spot's area
    over the cable, each part weighted by the cosine between the surface normal and the line of
    sight (Lambert). 1 would be a flat white card over the whole spot; a cable wider than the
    spot, centred, gives about 0.9."""

    SAMPLES = 401

    def __init__(self, spot_radius_mm: float, diameter_mm: float):
        r, half = spot_radius_mm, diameter_mm / 2
        u = np.linspace(-r, r, self.SAMPLES)  # across the spot, perpendicular to the cable
        chord = 2.0 * np.sqrt(np.maximum(r * r - u * u, 0.0)) / (math.pi * r * r)
        du = u[1] - u[0]
        self.offsets_mm = np.linspace(0.0, r + half, 200)
        share = []
        for y in self.offsets_mm:
            w = (u - y) / half
            facing = np.sqrt(np.maximum(1.0 - w * w, 0.0))
            share.append(float(np.sum(chord * facing) * du))
        self.shares = np.array(share)

    def __call__(self, offset_mm: float) -> float:
        return float(np.interp(abs(offset_mm), self.offsets_mm, self.shares, right=0.0))
