"""What the two light barriers of the physical cell see of the cable from a pose of the TCP.

B1's bundle of rays leaves its lens along its line of sight out to its far limit, B2's beam
crosses the jaws (verifier.cell.barriers: ReflexOptics, OneWayOptics); all of them are fixed in
the TCP frame and cast against the cable's multibody in PyBullet at each physics step. From the
rays that hit, B1's light is the spot's coverage of this cable (its surface drawn by the seed,
a bundle's wires each in its own colour) through B1's gain at the sensitivity taught at
commissioning; B2's is the share of its rays the cable blocks. How the barriers switch on what
they see is verifier.cell.barriers' (ReflexSwitching, OneWaySwitching). Units: m in the world
and the TCP frame, mm for B1's spot and light.
"""

from __future__ import annotations

import math

import numpy as np

from krlgen.model.cell import Cell
from verifier.cell.barriers import (
    BundleCoverage,
    OneWayOptics,
    ReflexGain,
    ReflexOptics,
    bundle_wires,
    coverage,
    reflex_bundle,
    taught_sensitivity,
)
from verifier.cell.bullet import BulletClient
from verifier.cell.cable import CABLE_GROUP
from verifier.cell.ideal_cell import IdealCell

MM = 0.001
# What the boxes that a resting cable is asked about (BarrierSight.may_cross) leave around the
# cable's surface (m): more than Bullet's ray test misses a capsule by.
RESTING_MARGIN_M = 0.001


class RestingCable:
    """The centre line (m, world: the fixture, every joint and the free end) of a cable that
    hangs still, and its bounds, for BarrierSight.may_cross while nothing moves it."""

    def __init__(self, line: np.ndarray):
        self.line = line
        self.lo = line.min(axis=0)
        self.hi = line.max(axis=0)


class BarrierSight:
    """B1's and B2's rays in the TCP frame and B1's light, for `cell` with its cable's surface
    drawn by `seed`; `r0` is the TCP's rotation at the start pose (B1's spot is horizontal
    there), `aperture_m` the open jaws' gap that B2's beam spans. The rays are cast in `client`
    against the multibody `cable` (None: a cell without a cable, nothing to see)."""

    def __init__(
        self,
        cell: Cell,
        seed: int,
        reflex: ReflexOptics,
        one_way: OneWayOptics,
        r0: np.ndarray,
        aperture_m: float,
        client: BulletClient,
        cable: int | None,
    ):
        self.client = client
        self.cable = cable
        self.reflex = reflex
        c = cell.cable
        geometry = IdealCell(cell)  # B1's lens and line of sight in the TCP frame, as there
        self._lens = np.array(geometry.lens_tool) * MM
        self._sight = np.array(geometry.sight_tool)
        b1 = cell.barriers.b1
        up = r0.T @ np.array([0.0, 0.0, 1.0])
        self.range_mm = (b1.range_min, b1.range_max)
        # The rays find the cable anywhere in the spot at B1's far limit; the light is then the
        # spot's coverage at the distance where they hit.
        far_spot = reflex.spot_radius_mm(b1.range_max, b1.range_max)
        self._bundle = reflex_bundle(far_spot, self._sight, up) * MM
        side = np.cross(self._sight, up)
        self._side = side / np.linalg.norm(side)  # across the line of sight, horizontal
        self._diameter_mm = c.diameter
        self._cable_radius_m = c.diameter / 2 * MM
        # This cable's surface: the nominal remission, varied from cable to cable.
        spread = reflex.remission_spread * float(np.random.default_rng([seed, 2]).standard_normal())
        self.remission = reflex.remission[c.surface] * max(0.2, 1.0 + spread)
        self.gain = ReflexGain(reflex, *self.range_mm)
        # A bundle's single wires, each sheath its own colour, turned about the bundle's axis
        # as this cable happens to hang at the grasp height.
        self.wires = None
        self._bundles: dict[int, BundleCoverage] = {}  # a bundle's coverage by its spot (0.1 mm)
        if c.wires > 1:
            draws = np.random.default_rng([seed, 3])
            twist = float(draws.uniform(0.0, 2 * math.pi / c.wires))
            colours = draws.uniform(-1.0, 1.0, c.wires) * reflex.colour_spread + 1.0
            self.wires = bundle_wires(
                c.wires, c.wire_diameter, c.diameter, twist, list(self.remission * colours)
            )
        # Set at commissioning on the cell's nominal cable (not this trial's draw of it) at the
        # scan distance: the technician taught one cable, the trials meet many.
        self.sensitivity = taught_sensitivity(
            reflex,
            self.gain,
            cell.cable,
            cell.scan_distance,
        )
        n = one_way.rays
        spread = np.linspace(-0.5, 0.5, n) * one_way.beam_diameter_mm if n > 1 else np.zeros(1)
        reach = aperture_m / 2 + 0.001
        z = cell.barriers.b2.offset_xi * MM
        beam_from = np.array([[0.0, reach, z + dz * MM] for dz in spread])
        beam_to = np.array([[0.0, -reach, z + dz * MM] for dz in spread])
        # Every ray's ends in the TCP frame, B1's 7 first, all starts and then all ends: one
        # product per step places them all.
        lens = self._lens + self._bundle
        self._b1_rays = n_b1 = len(lens)
        self._rays = m = len(lens) + len(beam_from)
        self._ray_ends = np.vstack(
            [lens, beam_from, lens + self._sight * (self.range_mm[1] * MM), beam_to]
        )
        ends = self._ray_ends  # their box in the TCP frame, turned with it: the box asked about
        self._rays_centre = (ends.max(axis=0) + ends.min(axis=0)) / 2
        self._rays_half = (ends.max(axis=0) - ends.min(axis=0)) / 2 + 1e-6
        # For a cable that rests (may_cross): each barrier's rays' box in the TCP frame,
        # widened by the cable's radius and a millimetre, and how far from the TCP any ray ends.
        widen = self._cable_radius_m + RESTING_MARGIN_M
        groups = (np.vstack([ends[:n_b1], ends[m : m + n_b1]]), np.vstack([beam_from, beam_to]))
        self._boxes_lo = np.array([g.min(axis=0) for g in groups]) - widen
        self._boxes_hi = np.array([g.max(axis=0) for g in groups]) + widen
        self._rays_reach_m = float(np.linalg.norm(ends, axis=1).max()) + widen

    def look(
        self, r: np.ndarray, p: np.ndarray, may_cross: bool | None = None
    ) -> tuple[tuple[float, float] | None, float]:
        """What the barriers see of the cable with the TCP at `p` turned by `r` (m, world): where
        the cable crosses B1's spot (`cable_in_spot`; None where no ray of B1 hits it) and the
        share of B2's rays it blocks. The rays are cast only where the cable may lie on one.
        For a cable that hangs still, `may_cross` is what `may_cross` (below) answered for this
        pose, asked for a tick's poses at once. For one that moves (None), Bullet's broadphase
        is asked whether a link of it lies in a box around the rays (the box of their ends in
        the TCP frame, turned with it and bounded along the world's axes): Bullet's ray test
        looks only at the bodies whose bounding boxes a ray crosses, the boxes this asks about
        first, at a fraction of the test's cost (the ends' own bounds, tighter, cost more than
        they save)."""
        cable = self.cable
        if cable is None or may_cross is False:
            return None, 0.0
        if may_cross is None:
            centre = r @ self._rays_centre + p
            half = np.abs(r) @ self._rays_half
            near = self.client.getOverlappingObjects(
                (centre - half).tolist(), (centre + half).tolist()
            )
            if near is None or not any(item[0] == cable for item in near):
                return None, 0.0
        m = self._rays
        points = (self._ray_ends @ r.T + p).tolist()
        hits = self.client.rayTestBatch(points[:m], points[m:], collisionFilterMask=CABLE_GROUP)
        n = self._b1_rays
        seen = self.cable_in_spot([hit for hit in hits[:n] if hit[0] == cable], r, p)
        beam = hits[n:]
        return seen, sum(1 for hit in beam if hit[0] == cable) / len(beam)

    def may_cross(self, resting: RestingCable, r: np.ndarray, p: np.ndarray) -> np.ndarray:
        """For each of the TCP's poses turned by `r[k]` at `p[k]` (m, world): whether a ray of B1
        or B2 may meet the resting cable. It may where the cable's box lies within reach of the
        rays and, in the TCP frame, some segment's box overlaps a barrier's rays' box. Each
        capsule lies in its segment's box widened by its radius (the rays' boxes are), so where
        this says no, no ray would hit: the ray test is left out, not changed. Asked for a
        tick's poses at once: on arrays this small numpy's cost is per call, not per pose."""
        gap = np.maximum(np.maximum(resting.lo - p, p - resting.hi), 0.0)
        near = np.einsum("ki,ki->k", gap, gap) <= self._rays_reach_m**2
        if not near.any():
            return near
        local = (resting.line - p[:, None, :]) @ r  # each point in each TCP frame: r.T (x - p)
        a, b = local[:, :-1, None, :], local[:, 1:, None, :]
        overlap = (np.minimum(a, b) <= self._boxes_hi) & (np.maximum(a, b) >= self._boxes_lo)
        return near & overlap.all(axis=3).any(axis=(1, 2))

    def cable_in_spot(self, hits: list, r: np.ndarray, p: np.ndarray) -> tuple | None:
        """Where the cable crosses B1's spot, from the rays that hit it: (the offset of its axis
        across the line of sight, the distance of its front), mm; None where no ray hits. The
        cable's axis lies one radius behind each hit point along its surface normal."""
        if not hits:
            return None
        lens = r @ self._lens + p
        sight = r @ self._sight
        side = r @ self._side
        offsets, depths = [], []
        for hit in hits:
            point, normal = np.array(hit[3]), np.array(hit[4])
            axis = point - self._cable_radius_m * normal
            offsets.append(float(np.dot(axis - lens, side)))
            depths.append(float(np.dot(point - lens, sight)))
        return sum(offsets) / len(offsets) / MM, min(depths) / MM

    def light(self, offset_mm: float, d_mm: float) -> float:
        """B1's excess gain for the cable `offset_mm` beside the spot's centre with its front
        `d_mm` away: the spot's Lambertian coverage (one round surface, or a bundle's wires)
        through B1's gain (ReflexGain) at the taught sensitivity."""
        spot = self.reflex.spot_radius_mm(d_mm, self.range_mm[1])
        if self.wires is None:
            light = self.remission * coverage(spot, self._diameter_mm)(offset_mm)
        else:
            key = max(1, round(spot * 10))  # the spot to 0.1 mm, as `coverage`
            if key not in self._bundles:
                self._bundles[key] = BundleCoverage(key / 10, self.wires)
            light = self._bundles[key](offset_mm)
        return self.sensitivity * self.gain(1.0, light, d_mm)
