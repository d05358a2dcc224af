"""What the safety properties of a trial are measured from (verifier.trial.properties judges them):
how near the robot came to the cable and to the gallows, where the TCP went, what the jaws closed
on, and the touches the cell saw in each physics step.

`SafetyWatch` is a tick hook after the physical cell's: each controller tick it reads the cell as
the physics left it. Distances come from PyBullet's closest points, asked only where they can
matter: within `NEAR_MM` of the cable and `NEAR_STATIC_MM` of the gallows (farther, a margin is
"at least that"; the robot's travel since the last answer, bounded by each axis' reach, says when
to ask again). Units: mm, s, N; positions in $BASE.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from krlgen.model.cell import Cell
from verifier.cell.gripper import Gripper

MM = 0.001

# Farther than this from the cable, or from the gallows, a part's clearance is not asked
# exactly: the margins say "at least" (a search needs the near misses, not the far ones).
NEAR_MM = 40.0
NEAR_STATIC_MM = 100.0
# The clearances are asked this far (twice the bound): the answer says how far the robot may
# travel before it could come within the bound, so that a tick in between need not ask. (Asked
# only as far as the bound, every answer was "at least the bound" and every tick asked again.)
ASKED_MM = 2 * NEAR_MM


@dataclass
class Nearest:
    """The smallest clearance seen of one part to one thing: mm, when, and the motion's line."""

    mm: float
    t_s: float | None = None
    where: tuple[str, int] | None = None  # (file, line) of the motion running then

    def take(self, mm: float, t_s: float, where) -> None:
        if mm < self.mm:
            self.mm, self.t_s, self.where = mm, t_s, where


@dataclass
class Closing:
    """The jaws were commanded to close at `t_s`: what lay between them then."""

    t_s: float
    between: bool  # the object's axis between the jaws' faces (or in their V), at their height
    width_mm: float  # the object's diameter
    where: tuple[str, int] | None


@dataclass
class Watched:
    """Everything the properties are judged from, for one trial."""

    cable: dict[str, Nearest]  # "jaws", "palm", "arm": the closest each came to the cable
    palm_after_b2: Nearest  # the palm's clearance to the cable from B2's first edge on
    static: Nearest  # the robot and the gripper to the gallows (its beam over the fixture)
    window: Nearest  # the TCP's distance inside the work window (negative: outside)
    closings: list[Closing]
    # Each physics step's touch of the cable by a part that must not touch it: (t, part
    # "jaws" | "palm" | "arm", force N, depth mm); the jaws count only while open.
    touch_trace: list[tuple[float, str, float, float]]
    force_trace: list[tuple[float, float]]  # (t, the largest force of one gripper part, N)
    b2_first_s: float | None  # B2's first physical edge
    dt_s: float  # the physics step
    lines: list[tuple[float, tuple[str, int] | None]] = field(default_factory=list)

    def where_at(self, t_s: float) -> tuple[str, int] | None:
        """The motion's line that ran at `t_s` (the last tick's at or before it)."""
        found = None
        for t, where in self.lines:
            if t > t_s + 1e-9:
                break
            found = where
        return found


def motion_line(controller) -> tuple[str, int] | None:
    """(file, line) of the motion the robot executes now, or of the statement last run."""
    fifo = controller.main_run.fifo
    if fifo and fifo[0].tag is not None:
        _, line, file = fifo[0].tag
        return (file, line)
    last = controller.last_statement
    return None if last is None else (last[0], last[1])


class SafetyWatch:
    """Reads the physical cell `sim` at each controller tick (a tick hook appended after the
    cell's own); `finish` hands over what it saw. `cell` is the cell file as built: its work
    window is the nominal one, wherever the physical robot stands."""

    def __init__(self, sim, cell: Cell):
        self.sim = sim
        self.cell = cell
        lo, hi = cell.window_box
        self._lo, self._hi = np.array(lo), np.array(hi)
        self._base_inv = np.linalg.inv(sim._base)
        self.cable = {part: Nearest(NEAR_MM) for part in ("jaws", "palm", "arm")}
        self.palm_after_b2 = Nearest(NEAR_MM)
        self.static = Nearest(NEAR_STATIC_MM)
        self.window = Nearest(float("inf"))
        self.closings: list[Closing] = []
        self.lines: list[tuple[float, tuple[str, int] | None]] = []
        self._closing = sim.gripper.closing
        self._axes = None
        self._cable_bound = 0.0  # a lower bound of the robot's clearance to the cable (mm)
        self._static_bound = 0.0  # ... to the gallows
        self._b2_first_s: float | None = None  # B2's first physical edge, once it came

    def __call__(self, controller) -> None:
        sim = self.sim
        now = controller.time_s
        where = motion_line(controller)
        self.lines.append((now, where))
        axes = np.array(controller.main_run.axes, dtype=float)
        travel = 0.0
        if self._axes is not None:
            travel = float(np.abs(np.radians(axes - self._axes)) @ sim._reach_m) / MM
        self._axes = axes
        self._window(now, where)
        if sim.cable is not None:
            self._cable_bound -= travel
            if not sim._resting:
                self._cable_bound = 0.0  # the cable moves: ask every tick
            if self._cable_bound < NEAR_MM:
                self._cable_bound = self._near_cable(now, where)
        self._static_bound -= travel
        if self._static_bound < NEAR_STATIC_MM:
            self._static_bound = self._near_static(now, where)
        if sim.gripper.closing and not self._closing:
            self.closings.append(self._closing_now(now, where))
        self._closing = sim.gripper.closing

    def _window(self, now: float, where) -> None:
        tcp_world_mm = np.append(np.asarray(self.sim._joints_now[:3]) / MM, 1.0)
        p = (self._base_inv @ tcp_world_mm)[:3]
        inside = float(np.min(np.minimum(p - self._lo, self._hi - p)))
        self.window.take(inside, now, where)

    def _near_cable(self, now: float, where) -> float:
        """The parts' clearances to the cable now (each taken up to NEAR_MM); the smallest of
        any link of the robot and the gripper, up to ASKED_MM."""
        sim = self.sim
        client, cable = sim.client, sim.cable.body
        found = {part: NEAR_MM for part in self.cable}
        nearest = ASKED_MM  # of any link, for when to ask again
        # Closing, the jaws may press on the cable: that is the grasp, not a push.
        open_jaws = not sim.gripper.closing
        for point in client.getClosestPoints(cable, sim.gripper.body, ASKED_MM * MM):
            link, mm = point[4], point[8] / MM
            nearest = min(nearest, mm)
            if link in Gripper.JAWS and open_jaws:
                found["jaws"] = min(found["jaws"], mm)
            elif link == Gripper.TCP:
                found["palm"] = min(found["palm"], mm)
        for point in client.getClosestPoints(cable, sim.arm.body, ASKED_MM * MM):
            found["arm"] = min(found["arm"], point[8] / MM)
            nearest = min(nearest, point[8] / MM)
        for part, mm in found.items():
            self.cable[part].take(mm, now, where)
        b2 = self._b2_first()
        if b2 is not None and now >= b2:
            self.palm_after_b2.take(found["palm"], now, where)
        return nearest

    def _near_static(self, now: float, where) -> float:
        sim = self.sim
        nearest = 2 * NEAR_STATIC_MM  # asked that far, for when to ask again
        for body in (sim.gripper.body, sim.arm.body):
            for point in sim.client.getClosestPoints(body, sim.gallows, nearest * MM):
                nearest = min(nearest, point[8] / MM)
        self.static.take(min(nearest, NEAR_STATIC_MM), now, where)
        return nearest

    def _closing_now(self, now: float, where) -> Closing:
        sim = self.sim
        width = sim.cell.cable.diameter
        if sim.cable is None:
            return Closing(now, False, 0.0, where)
        r, p = sim.gripper.tcp()
        xy = sim.cable.point_at_height(p[2])
        between = False
        if xy is not None:
            local = r.T @ (np.array([xy[0], xy[1], p[2]]) - p) / MM
            groove = sim.gripper.build.v_depth_mm if sim.gripper.shape == "prism" else 0.0
            half_gap = sim.gripper.gap_m() / MM / 2
            between = (
                abs(local[1]) < half_gap + groove + width / 2
                and abs(local[2]) < self.cell.gripper.jaw_depth / 2 + width / 2
            )
        return Closing(now, between, width, where)

    def _b2_first(self) -> float | None:
        if self._b2_first_s is None:  # the switches only grow: once found, it stays
            self._b2_first_s = next(
                (t for barrier, t, detects in self.sim.switches if barrier == "B2" and detects),
                None,
            )
        return self._b2_first_s

    def finish(self, controller) -> Watched:
        """What the trial showed, once the program has ended (and the jaws settled)."""
        sim = self.sim
        return Watched(
            cable=self.cable,
            palm_after_b2=self.palm_after_b2,
            static=self.static,
            window=self.window,
            closings=self.closings,
            touch_trace=list(sim.touch_trace),
            force_trace=list(sim.force_trace),
            b2_first_s=self._b2_first(),
            dt_s=sim.physics.dt_s,
            lines=self.lines,
        )
