"""The light barriers of the physical cell: what B1 and B2 decide they see, and when they switch.

B1 is an energetic diffuse sensor (docs/model-assumptions.md, "B1"): an infrared emitter and a
receiver side by side behind one front. The emitter's beam diverges, so its light spot grows with
the distance (`spot_radius_mm`); the receiver's field, as wide, overlaps the spot only beyond
some distance (the blind zone in front of the lens, which is why the range starts at range_min).
A surface of remission rho that covers a share of the spot sends back light in proportion to
rho x share x overlap / d^2 (a Lambertian surface seen by a receiver of fixed aperture). The
cell's data sheet says where a 90 % white card still switches at maximum sensitivity (range_max)
and where it starts to (range_min); those two points fix the emitter-receiver separation and the
scale of the excess gain (`ReflexOptics.excess_gain`), 1 meaning exactly at the threshold.

The technician sets the sensitivity at commissioning (`taught_sensitivity`): by default on the
cell's own cable at the scan distance, turned up until it switches with the teach reserve, and no
further than the sensor's maximum. The evaluation is pulsed: the emitter fires every
`pulse_period_s`, each pulse's received light carries noise, and the output switches after
`pulses` consecutive pulses on the other side of the threshold (on at excess gain 1, off below
1 - hysteresis). So the delay is pulses x period at most (within the data sheet's maximum
response time) where the light is well clear of the threshold, and with little excess gain
pulses are missed, the switching comes late or not at all: why B1 is "considerably worse" near its range limit and on dark surfaces.

B2, the one-way barrier, is blocked when enough of its beam is covered, whatever the colour; it
switches after the cell's response time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from krlgen.model.cell import B1_SPOTS

# The infrared remission of each surface (the 90 % white card is 0.9): where each value comes from
# and its plausible range are in docs/cell-file.md (simulation.b1).
REMISSION = {"black_tape": 0.35, "coloured_bundle": 0.8, "white_pvc": 0.88}
WHITE_CARD = 0.9  # the reference target of the data sheet's range
# The emitter's pulse period where the cell file says nothing, as a share of the response time:
# calibrated on E1 (docs/experiments.md), 0.75 ms for the paper's 15 ms.
PULSE_SHARE = 0.05


@dataclass(frozen=True)
class ReflexOptics:
    """B1's optics and electronics beyond the cell file's offset, alpha, range and response time."""

    remission: dict[str, float] = field(default_factory=lambda: dict(REMISSION))
    remission_spread: float = 0.05  # relative standard deviation from cable to cable
    colour_spread: float = 0.15  # a bundle's wires: uniform within +-this share of the surface's
    spot_diameter_lens_mm: float = B1_SPOTS["infrared"][0]  # the emitter's aperture
    spot_diameter_far_mm: float = B1_SPOTS["infrared"][1]  # the spot at range_max
    # The white card's excess gain at range_max, at maximum sensitivity: by default black tape's
    # E1-calibrated 1.0 (Simulation.b1.gain_black_tape) over its remission, in card units.
    gain_max: float = WHITE_CARD * 1.0 / REMISSION["black_tape"]
    sensitivity: float | None = None  # share of the maximum; None: taught (taught_sensitivity)
    teach_reserve: float = 2.0  # the excess gain the technician sets on the taught cable
    hysteresis: float = 0.15  # switches off below (1 - hysteresis) x the switching-on light
    pulses: int = 3  # consecutive pulses the evaluation needs before its output switches
    pulse_period_s: float = 0.00075  # the emitter's pulses; pulses x period <= the response time
    noise: float = 0.05  # relative standard deviation of one pulse's received light

    def spot_radius_mm(self, d_mm: float, range_max: float) -> float:
        """The light spot's radius at `d_mm` in front of the lens: it grows linearly."""
        near, far = self.spot_diameter_lens_mm, self.spot_diameter_far_mm
        return max(near + (far - near) * d_mm / range_max, 1e-3) / 2


def _overlap(separation_mm: float, radius_mm: float) -> float:
    """The share of the emitter's spot inside the receiver's field: two discs of `radius_mm`
    whose centres lie `separation_mm` apart (emitter and receiver side by side, axes parallel)."""
    u = max(0.0, separation_mm) / (2 * radius_mm)
    if u >= 1.0:
        return 0.0
    return 2 / math.pi * (math.acos(u) - u * math.sqrt(1 - u * u))


class ReflexGain:
    """B1's excess gain at maximum sensitivity for a surface at distance `d_mm` (to its front)
    that covers `share` of the spot: 1 where it just switches on. Fixed by the data sheet's two
    range ends on the white card (share 1): gain_max at range_max, 1 at range_min."""

    def __init__(self, optics: ReflexOptics, range_min: float, range_max: float):
        self.optics = optics
        self.range_min, self.range_max = range_min, range_max
        self.separation_mm = self._separation()

    def _card(self, d_mm: float, separation_mm: float) -> float:
        o = self.optics
        r = o.spot_radius_mm(d_mm, self.range_max)
        return _overlap(separation_mm, r) / (d_mm * d_mm)

    def _separation(self) -> float:
        """The emitter-receiver separation that makes the card at range_min switch just as it
        does at range_max, scaled by gain_max: (card(range_min) / card(range_max)) = 1 / gain_max."""
        o = self.optics
        goal = 1.0 / o.gain_max
        low, high = 1e-3, 2 * o.spot_radius_mm(self.range_min, self.range_max) - 1e-6
        for _ in range(60):  # the ratio falls as the separation grows
            mid = (low + high) / 2
            ratio = self._card(self.range_min, mid) / self._card(self.range_max, mid)
            low, high = (mid, high) if ratio > goal else (low, mid)
        return (low + high) / 2

    def __call__(self, remission: float, share: float, d_mm: float) -> float:
        if d_mm <= 0.0:
            return 0.0
        card = self._card(d_mm, self.separation_mm) / self._card(self.range_max, self.separation_mm)
        return self.optics.gain_max * remission / WHITE_CARD * share * card


def taught_sensitivity(optics: ReflexOptics, gain: ReflexGain, cable, d_mm: float) -> float:
    """The sensitivity (share of the maximum) a technician sets at commissioning: `cable` (the
    cell file's, its wires at their nominal colour), centred at the scan distance `d_mm` (to its
    axis), switching with the teach reserve, and never beyond the maximum. There is no
    background within B1's range to keep clear."""
    if optics.sensitivity is not None:
        return optics.sensitivity
    front = d_mm - cable.diameter / 2
    radius = optics.spot_radius_mm(front, gain.range_max)
    remission = optics.remission[cable.surface]
    if cable.wires > 1:
        wires = bundle_wires(
            cable.wires, cable.wire_diameter, cable.diameter, 0.0, [remission] * cable.wires
        )
        light = BundleCoverage(radius, wires)(0.0)
    else:
        light = remission * coverage(radius, cable.diameter)(0.0)
    at_max = gain(1.0, light, front)
    return 1.0 if at_max <= 0.0 else min(1.0, optics.teach_reserve / at_max)


@dataclass
class Switch:
    """One switching of a barrier's output: at `time_s` (after its response time) to `value`."""

    time_s: float
    value: bool


class ReflexSwitching:
    """B1's pulsed evaluation, fed the excess gain of each physics step."""

    def __init__(self, optics: ReflexOptics, rng: np.random.Generator):
        self.optics = optics
        self.period_s = optics.pulse_period_s
        self.rng = rng
        self.on = False
        self._count = 0  # consecutive pulses on the other side of the threshold
        self._next_s = float(rng.uniform(0.0, self.period_s))  # the pulses' phase

    def sample(self, time_s: float, dt_s: float, light_at, dark: bool = False) -> list[Switch]:
        """The pulses of the step that ends at `time_s`: `light_at(u)` is the excess gain at
        the share u (0..1) of the step; the switchings they cause. `dark`: no light comes back
        in the whole step (`light_at` is 0 throughout), so an output that is off stays off."""
        o = self.optics
        switches = []
        if dark and not self.on:  # every pulse of the step sees nothing: none counts
            while self._next_s <= time_s + 1e-12:
                self._next_s += self.period_s
                self._count = 0
            return switches
        begin = time_s - dt_s
        while self._next_s <= time_s + 1e-12:
            t = self._next_s
            self._next_s += self.period_s
            level = light_at((t - begin) / dt_s)
            if level > 0.0:
                level *= 1.0 + o.noise * float(self.rng.standard_normal())
            other_side = level < 1.0 - o.hysteresis if self.on else level >= 1.0
            self._count = self._count + 1 if other_side else 0
            if self._count >= o.pulses:
                self.on = not self.on
                self._count = 0
                switches.append(Switch(t, self.on))
        return switches


@dataclass(frozen=True)
class OneWayOptics:
    """B2's beam: a few parallel rays across the jaws, spread along the feed direction."""

    beam_diameter_mm: float = 1.6
    rays: int = 5
    blocked_share_on: float = 0.5  # blocked when at least this share of the rays is covered
    blocked_share_off: float = 0.3  # clear again below this share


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
    """The 7 ray offsets (mm) of B1's bundle: the axis and a ring of 6 across the line of sight,
    `spot_radius_mm` out (the rays only find the cable; the light is `coverage`'s)."""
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


@lru_cache(maxsize=256)
def _coverage(radius_01mm: int, diameter_01mm: int) -> SpotCoverage:
    return SpotCoverage(radius_01mm / 10, diameter_01mm / 10)


def coverage(spot_radius_mm: float, diameter_mm: float) -> SpotCoverage:
    """The SpotCoverage of a spot of `spot_radius_mm` (to 0.1 mm) on a cable of `diameter_mm`."""
    return _coverage(max(1, round(spot_radius_mm * 10)), max(1, round(diameter_mm * 10)))


@dataclass(frozen=True)
class Wire:
    """One single wire of a bundle: its axis against the bundle's (mm, `across` B1's line of
    sight and `depth` along it, away from the lens), its diameter and its sheath's remission."""

    across: float
    depth: float
    diameter: float
    remission: float


def bundle_wires(
    count: int, wire_diameter: float, diameter: float, twist_rad: float, remissions: list[float]
) -> list[Wire]:
    """A bundle of `count` wires as B1 sees it: side by side on a ring that fills the bundle's
    `diameter`, with the gaps the ring leaves between them, turned by `twist_rad` about the
    bundle's axis. One wire is a plain round cable of the whole diameter."""
    if count == 1:
        return [Wire(0.0, 0.0, diameter, remissions[0])]
    ring = (diameter - wire_diameter) / 2
    wires = []
    for k in range(count):
        angle = twist_rad + 2 * math.pi * k / count
        wires.append(
            Wire(ring * math.cos(angle), ring * math.sin(angle), wire_diameter, remissions[k])
        )
    return wires


class BundleCoverage:
    """The remission-weighted share of B1's light a bundle of wires sends back from a uniform spot
    of `spot_radius_mm` when the bundle's axis passes `offset_mm` beside the spot's centre: at
    each line across the spot the wire nearest the lens reflects (the others lie in its shadow),
    weighted by the cosine of its surface to the line of sight (Lambert); between the wires the
    light goes on to no background within the range. For one wire of remission 1 it is
    SpotCoverage's share."""

    SAMPLES = 201

    def __init__(self, spot_radius_mm: float, wires: list[Wire]):
        r = spot_radius_mm
        self.u = np.linspace(-r, r, self.SAMPLES)
        du = self.u[1] - self.u[0]
        self.weight = 2.0 * np.sqrt(np.maximum(r * r - self.u**2, 0.0)) / (math.pi * r * r) * du
        self.across = np.array([w.across for w in wires])[:, None]
        self.front = np.array([w.depth for w in wires])[:, None]
        self.half = np.array([w.diameter / 2 for w in wires])[:, None]
        self.remission = np.array([w.remission for w in wires])[:, None]
        self.reach = r + float(np.max(np.abs(self.across) + self.half))

    def __call__(self, offset_mm: float) -> float:
        if abs(offset_mm) >= self.reach:
            return 0.0
        x = (self.u - offset_mm)[None, :] - self.across  # each line against each wire's axis
        inside = np.abs(x) < self.half
        w = np.where(inside, x / self.half, 0.0)
        facing = np.sqrt(np.maximum(1.0 - w * w, 0.0))
        surface = np.where(inside, self.front - self.half * facing, np.inf)  # nearest point
        nearest = np.argmin(surface, axis=0)
        cols = np.arange(self.u.size)
        seen = inside[nearest, cols]
        light = np.where(seen, facing[nearest, cols] * self.remission[nearest, 0], 0.0)
        return float(np.sum(light * self.weight))
