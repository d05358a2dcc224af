"""The physical cell (`krlgen verify`): PyBullet's robot, gripper, gallows, cable and light
barriers, co-simulated with the controller model.

World frame: the robot foot ($WORLD = $ROBROOT), in metres; the cell file's mm and the
controller's axes are converted here. Every physics step the controller's axes, interpolated
between its 12 ms ticks, drive two multibodies: the KR 15 (verifier.cell.arm), built from the robot
model, and the gripper (verifier.cell.gripper) on its position-controlled gantry, which puts the TCP
where `tcp_pose` of the same axes puts it; the gripper's jaws follow the controller's outputs.
The cable (verifier.cell.cable) hangs from the gallows' fixture, drawn within its tolerance together
with its plastic bend by the seed; it is settled once, before the robot is built, and restored
for each trial. A cell may be built without a cable (nothing to find). B1 and B2 look at the
cable at the end of every physics step (verifier.cell.sight), and the switchings of what they see
(verifier.cell.barriers) drive the controller's inputs at the times they switch.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Self

import numpy as np

from krlgen.model.cell import Cell
from krlgen.model.frames import Frame, abc_from_matrix
from krlgen.model.robot import MODELS
from verifier.cell.arm import DEFAULT_ARM, Arm, ArmBuild
from verifier.cell.barriers import OneWayOptics, OneWaySwitching, ReflexOptics, ReflexSwitching
from verifier.cell.bullet import BulletClient, bounds_corners, pb, placeholder_visual
from verifier.cell.cable import (
    CABLE_GROUP,
    GRAVITY_M_S2,
    SOLID_GROUP,
    Cable,
    CableModel,
    CableShape,
    settle,
)
from verifier.cell.gripper import Gripper, GripperBuild
from verifier.cell.sight import BarrierSight, RestingCable
from verifier.controller.kinematics import flange_pose

__all__ = ["ArmBuild", "CellSim", "GraspState", "GripperBuild", "Physics", "Placement"]

MM = 0.001


@dataclass(frozen=True)
class Physics:
    """The solver settings measured as stable and fast enough (docs/sources.md, "PyBullet")."""

    dt_s: float = 0.004
    solver_iterations: int = 10
    contact_erp: float = 0.02  # the default flings a pinched cable at up to 80 m/s
    friction_erp: float = 0.02
    # Not stepped while the cable hangs still and the robot stays clear of it (CellSim.
    # _cable_rests); False steps every physics step, as a reference.
    skip_while_resting: bool = True


@dataclass(frozen=True)
class GraspState:
    """What the verdict reads of the cell after a trial."""

    held: bool  # both jaws press on the cable, which lies between them
    in_prism: bool  # held, and centred in the jaws' V (not on a land or a jaw edge)
    cable_xy_mm: tuple[float, float] | None  # the cable at the TCP's height, base frame
    cable_in_jaws_mm: tuple[float, float] | None  # ... in the TCP frame: (closing y, approach z)
    jaw_gap_mm: float  # between the jaws' faces
    max_contact_force_n: float  # the largest normal force of one gripper part on the cable
    jaw_touched_before_grip: bool  # a jaw (its edge or face) touched the cable while open
    palm_touched: bool  # the cable reached the palm or the housing
    jaw_touch_force_n: float = 0.0  # the largest normal force of a jaw's touch while open
    arm_touched: bool = False  # the robot arm (not the gripper) struck the cable


@dataclass(frozen=True)
class Placement:
    """Where the cable hangs and how it is bent, given rather than drawn by the seed (a
    falsifier's trial, a scenario file: verifier.trial.scenario); None leaves a value to the
    seed's draw."""

    fixture_mm: tuple[float, float, float] | None = None  # the plug, in $BASE
    bend_deg: float | None = None  # the plastic bend along the whole cable
    bend_heading_deg: float | None = None  # the plane of the bend about the vertical, from x


DEFAULT_CABLE = CableModel()
DEFAULT_PHYSICS = Physics()
DEFAULT_GRIPPER = GripperBuild()
DEFAULT_REFLEX = ReflexOptics()
DEFAULT_ONE_WAY = OneWayOptics()


class CellSim:
    """The physical cell of `cell`, its uncertainties drawn by `seed`: `attach(controller)` makes
    it follow the controller's axes and outputs and drive the barriers' inputs.

    `gui=True` opens PyBullet's window (paced to real time) where `$DISPLAY` is set, and stays in
    DIRECT mode elsewhere (`self.gui` tells which). `with_cable=False` builds the cell without
    a cable: the seed draws the same cell, the barriers see nothing, nothing can be held.
    `visuals=False` builds a cell that nothing will render (a trial without `--report`): its
    bodies get a placeholder for their looks (bullet.placeholder_visual), which costs nothing
    to build; the physics and the barriers' rays are the same. `once=True` builds a cell for one
    trial: `reset` only until the physics first steps (attach's), after that it raises, and the
    settled cell is never saved (saveState serialises every body: 3 ms, a fifth of building
    the cell)."""

    def __init__(
        self,
        cell: Cell,
        seed: int = 0,
        *,
        cable_model: CableModel = DEFAULT_CABLE,
        physics: Physics = DEFAULT_PHYSICS,
        gripper: GripperBuild = DEFAULT_GRIPPER,
        reflex: ReflexOptics = DEFAULT_REFLEX,
        one_way: OneWayOptics = DEFAULT_ONE_WAY,
        start_axes: tuple[float, ...] | None = None,
        arm: ArmBuild = DEFAULT_ARM,
        gui: bool = False,
        with_cable: bool = True,
        visuals: bool = True,
        once: bool = False,
        placement: Placement | None = None,
    ):
        from verifier.controller.kinematics import start_axes as cell_start_axes

        self.cell = cell
        self.seed = seed
        self.physics = physics
        self.reflex = reflex
        self.one_way = one_way
        self.model = MODELS[cell.robot.model]
        self._base = _matrix(cell.robot.base.frame)
        self._tool = _matrix(cell.robot.tool.frame)
        self.start_axes = tuple(start_axes or cell_start_axes(cell))
        self._r0 = self.tcp_world(self.start_axes)[:3, :3]
        c = cell.cable
        rng = np.random.default_rng(seed)
        fixture, tol = cell.gallows.fixture, cell.gallows.fixture_tolerance
        drawn = np.array([fixture.x, fixture.y, fixture.z]) + rng.uniform(-1, 1, 3) * [
            tol.x,
            tol.y,
            tol.z,
        ]
        self.bend_deg = max(0.0, c.rest_bend + float(rng.uniform(-1, 1)) * c.bend_uncertainty)
        self.bend_heading_deg = float(rng.uniform(0.0, 360.0))
        if placement is not None:
            if placement.fixture_mm is not None:
                drawn = np.array(placement.fixture_mm, dtype=float)
            if placement.bend_deg is not None:
                self.bend_deg = max(0.0, float(placement.bend_deg))
            if placement.bend_heading_deg is not None:
                self.bend_heading_deg = float(placement.bend_heading_deg)
        self.fixture_mm = tuple(float(v) for v in drawn)  # base frame
        fixture_world = (self._base @ np.append(drawn, 1.0))[:3] * MM

        # PyBullet's window only where there is a display to show it on.
        self.gui = gui and bool(os.environ.get("DISPLAY"))
        self.client = cid = BulletClient(gui=self.gui)
        if self.gui:
            cid.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0)
            cid.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 0)
            cid.resetDebugVisualizerCamera(1.6, 60.0, -20.0, list(fixture_world - [0, 0, 0.3]))
        cid.setGravity(0, 0, -GRAVITY_M_S2)
        cid.setPhysicsEngineParameter(
            fixedTimeStep=physics.dt_s,
            numSolverIterations=physics.solver_iterations,
            contactERP=physics.contact_erp,
            frictionERP=physics.friction_erp,
        )
        heading = math.radians(self.bend_heading_deg) + math.radians(cell.robot.base.frame.a)
        visual = -1 if visuals or self.gui else placeholder_visual(cid)
        self.cable: Cable | None = None
        if with_cable:
            self.cable = Cable(
                cid,
                CableShape(tuple(fixture_world), math.radians(self.bend_deg), heading),
                c.length * MM,
                c.diameter * MM,
                c.mass_per_length,
                c.bending_stiffness,
                cable_model,
                visual,
            )
        beam = cid.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.05, 0.2, 0.02])
        self.gallows = cid.createMultiBody(
            0, beam, visual, basePosition=list(fixture_world + [0, 0, 0.035])
        )
        cid.setCollisionFilterGroupMask(self.gallows, -1, SOLID_GROUP, SOLID_GROUP | CABLE_GROUP)
        # The cable settles before the robot is built, as it is hung before the robot moves: the
        # settled shape is bit for bit the same with the robot standing clear, and each of its
        # ~200 steps costs half as much without the arm's and the gantry's joints to solve.
        if self.cable is not None:
            settle(cid, self.cable, physics.dt_s)
        self.arm = Arm(cid, self.model, arm, visual)
        self.arm.place(self.start_axes)
        self.gripper = Gripper(cid, cell, gripper, self._r0, visual)
        self._start_joints = self._joints(self.start_axes)
        self.gripper.place(self._start_joints)
        self.gripper.command(closing=False)
        # How far a turn of each axis (rad) moves a point of the robot at most (m): the arm's
        # links and the gripper it carries (its open jaws' bounds: closing moves them inwards).
        flange = self.arm.link_pose(Arm.FLANGE)
        carried = np.vstack(
            [bounds_corners(cid, self.gripper.body, link) for link in (Gripper.TCP, *Gripper.JAWS)]
        )
        self._reach_m = self.arm.reach_m((carried - flange[:3, 3]) @ flange[:3, :3])
        # The settled cell, for reset(): saved when the physics first steps (_stepped), since
        # until then nothing has moved the cable; never for a cell built `once`.
        self._once = once
        self._settled: int | None = None
        self._has_stepped = False
        if self.gui:
            cid.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 1)

        # What B1 and B2 see of the cable from a pose of the TCP (their rays, B1's light).
        self.sight = BarrierSight(
            cell,
            seed,
            reflex,
            one_way,
            self._r0,
            self.gripper.aperture_m,
            cid,
            None if self.cable is None else self.cable.body,
        )
        self.reset()

    # --- geometry ----------------------------------------------------------------------------

    def tcp_world(self, axes) -> np.ndarray:
        """The TCP in the world at `axes`, 4x4, mm."""
        return flange_pose(self.model, axes) @ self._tool

    def _joints(self, axes) -> np.ndarray:
        """The gantry's joints that put the gripper's TCP where `axes` put the robot's."""
        return self._joints_at(self.tcp_world(axes))

    def _joints_at(self, pose: np.ndarray) -> np.ndarray:
        """The gantry's joints that put the gripper's TCP at `pose` (tcp_world's)."""
        rel = pose[:3, :3] @ self._r0.T  # = Rz(a) Ry(b) Rx(c), small turns away from the start
        a, b, c = (math.radians(v) for v in abc_from_matrix(rel.tolist()))
        return np.array([*(pose[:3, 3] * MM), a, b, c])

    # --- trials ------------------------------------------------------------------------------

    def reset(self, axes: tuple[float, ...] | None = None, time_s: float = 0.0) -> None:
        """Back to the settled cell, the gripper open at `axes` (default: the start pose)."""
        if self._has_stepped:  # else the cable hangs as it was built
            if self._once:
                raise RuntimeError(
                    "a cell built for one trial (once=True) is reset only before it steps"
                )
            self.client.restoreState(self._settled)
        joints = self._start_joints if axes is None else self._joints(axes)
        self.gripper.place(joints)
        self.gripper.command(closing=False)
        self.arm.place(self.start_axes if axes is None else axes)
        self.time_s = time_s
        self._axes = None if axes is None else tuple(axes)
        self._resting = False  # the physics not stepped while the cable rests (_cable_rests)
        self._resting_line: RestingCable | None = None  # its centre line (_resting_cable)
        self._rest_budget_m = 0.0
        self._robot_near = False  # the last clearance found the robot within CLEARANCE_RANGE_M
        self._pushed = False  # something other than the robot pushes the cable (push_cable)
        self._joints_now = joints
        rng = np.random.default_rng([self.seed, 1])
        self.b1 = ReflexSwitching(self.reflex, rng)
        self._seen_before: tuple | None = None  # the cable in B1's spot at the last step
        self.b2 = OneWaySwitching(self.one_way, self.cell.barriers.b2.response_time)
        self.switches: list[tuple[str, float, bool]] = []  # (barrier, time_s, detects)
        # Per physics step: time, B1's light, B1's output, B2's covered share, B2's output.
        self.trace: list[tuple[float, float, bool, float, bool]] = []
        self.max_contact_force_n = 0.0
        self.jaw_touched_before_grip = False
        self.jaw_touch_force_n = 0.0
        self.palm_touched = False
        self.arm_touched = False
        # Each physics step's touches of the cable that no part but the closing jaws may make,
        # (time, part, force, depth) (_touch); and per stepped contact, the largest force of
        # one gripper part on the cable.
        self.touch_trace: list[tuple[float, str, float, float]] = []
        self.force_trace: list[tuple[float, float]] = []
        self._wall_start = time.perf_counter()
        self._sim_start = time_s

    # Broken devices (verifier.trial.faults): each sees the valves' commands, the barriers'
    # switchings and the reed switches before they take effect, and may change them
    # (`valves`, `switchings`, `feedback`).
    device_faults: tuple = ()

    def attach(self, controller) -> None:
        """Start a trial on `controller`: the cell restored, the gripper at the controller's axes,
        and a tick hook that steps the physics up to each tick and drives the barriers' inputs
        (and the gripper's feedback inputs, where the cell has them)."""
        self.reset(tuple(controller.main_run.axes), controller.time_s)
        io = self.cell.io
        for index, active in ((io.b1_in, io.b1_active), (io.b2_in, io.b2_active)):
            idle = active == "low"
            if controller.physical_input(index) != idle:
                controller.set_input(index, idle)
        self._drive_feedback(controller)
        controller.tick_hooks.append(self)

    def __call__(self, controller) -> None:
        io = self.cell.io
        opening = controller.outputs[io.gripper_open_out]
        closing = controller.outputs[io.gripper_close_out]
        for fault in self.device_faults:
            opening, closing = fault.valves(opening, closing)
        self.command_gripper(opening, closing)
        switches = self.follow(controller.time_s, controller.main_run.axes)
        for fault in self.device_faults:
            switches = fault.switchings(switches)
        for barrier, time_s, detects in switches:
            index, active = (
                (io.b1_in, io.b1_active) if barrier == "B1" else (io.b2_in, io.b2_active)
            )
            controller.set_input(index, detects if active == "high" else not detects, time_s)
        self._drive_feedback(controller)

    def _drive_feedback(self, controller) -> None:
        """The gripper's reed switches onto io.gripper_opened_in and _closed_in, once per tick
        (the program reads them only after waiting the closing time)."""
        io = self.cell.io
        opened, closed = self.gripper.feedback()
        for fault in self.device_faults:
            opened, closed = fault.feedback(opened, closed)
        for index, value in ((io.gripper_opened_in, opened), (io.gripper_closed_in, closed)):
            if index is not None and controller.physical_input(index) != value:
                controller.set_input(index, value)

    def command_gripper(self, opening: bool, closing: bool) -> None:
        """The two valves: one of them on moves the jaws; both or none keep them where they go."""
        if opening != closing and closing != self.gripper.closing:
            self.gripper.command(closing)

    def follow(self, time_s: float, axes) -> list[tuple[str, float, bool]]:
        """Step the physics up to `time_s`, the robot moving evenly from its last axes to `axes`;
        the barriers' switchings in that time, (barrier, time_s, detects)."""
        axes = tuple(float(a) for a in axes)
        if self._axes is None:
            self._axes = axes
            self._joints_now = self._joints(axes)
            self.gripper.place(self._joints_now)
            self.arm.place(axes)
        dt = self.physics.dt_s
        steps = round((time_s - self.time_s) / dt)
        if steps <= 0:
            self._axes = axes
            return []
        if abs(steps * dt - (time_s - self.time_s)) > 1e-6:
            raise ValueError(f"the physics step {dt} s does not divide the time to {time_s} s")
        start = np.array(self._axes)
        goal = np.array(axes)
        t0 = self.time_s
        found = len(self.switches)
        axis_speed = (goal - start) / (steps * dt)
        if self._cable_rests(start, goal):
            self._follow_resting(start, goal, steps, axis_speed)
        else:
            self._stepped()
            before = start
            move = goal - start
            for k in range(1, steps + 1):
                now = start + move * (k / steps)
                joints = self._joints(now)
                velocity = (joints - self._joints_now) / dt
                # A position-controlled joint reaches its target at once and then moves on at
                # the target speed for the step (Bullet's motor: the velocity it solves for is
                # the position error over dt plus the target velocity). Targeted where the step
                # begins, at the step's speed, the robot ends the step where the axes are when
                # the barriers look; targeted at the step's end, it would stand one step (4 ms)
                # ahead of them and hide 4 ms of every barrier's latency.
                self.gripper.drive(self._joints_now, velocity)
                self.arm.drive(before, axis_speed)
                self._joints_now = joints
                before = now
                if self.cable is not None:
                    self.cable.apply_bending()
                self.client.stepSimulation()
                self.time_s = t0 + k * dt
                self._sense()
                self._watch_contacts()
        self._axes = axes
        if self.gui:  # watchable: no faster than real time
            ahead = (self.time_s - self._sim_start) - (time.perf_counter() - self._wall_start)
            if ahead > 0:
                time.sleep(ahead)
        return self.switches[found:]

    # While the cable hangs still and nothing of the robot comes within this distance of it,
    # nothing can move it: the cell does not step the physics (_cable_rests). Bullet's contact
    # between two bodies a distance d apart pushes only when they close by more than d within
    # the step (the solver's normal impulse is (-closing speed - d / dt) times the effective
    # mass, clamped at zero, and friction is bounded by it), and the clearance is spent on the
    # robot's travel, so any margin above zero would do: 1 mm covers the distance query's
    # tolerance and the creep (under 1 mm/s) that resting leaves out (docs/sources.md, PyBullet).
    # Until December 2026 this was a cautious 20 mm, and the cable was stepped for nothing during
    # the last 20 mm of every approach (a tenth of a trial's cost).
    REST_CLEARANCE_M = 0.001

    def _cable_rests(self, start: np.ndarray, goal: np.ndarray) -> bool:
        """Whether the cable stays as it is while the robot moves from `start` to `goal`
        (axes, deg): it hangs still (its links slower than 1 mm/s on average, as at the end of
        settling), the jaws stand at the end of their travel, and no point of the arm or the
        gripper comes within REST_CLEARANCE_M of it on the way (none travels farther than the
        sum of each axis' turn times its reach, Arm.reach_m). Then stepping the physics would
        only keep the cable where it hangs, and the cell does not step it (`_follow_resting`):
        most of a trial's approach and scan costs no physics. The clearance once measured
        lasts until the robot's travel since has used it up (`_rest_budget_m`)."""
        cable = self.cable
        if cable is None or not self.physics.skip_while_resting or self.gui:
            return False
        travel = float(np.abs(np.radians(goal - start)) @ self._reach_m)
        if self._pushed:  # forces wait for the next step: step it, then ask again
            self._pushed = False
            return False
        if not self.gripper.jaws_at_rest():
            return False
        if self._resting and travel <= self._rest_budget_m:
            self._rest_budget_m -= travel
            return True
        # A cable still swinging is stepped wherever the robot is: asked first, since the
        # clearance costs about seven times as much.
        if not self._resting and cable.kinetic_energy() >= cable.rest_energy:
            return False
        # With the robot near, the question this tick needs answered first: does anything come
        # within the clearance plus the tick's travel? A shorter look costs about half as much,
        # and near the cable the answer is mostly yes.
        needed = self.REST_CLEARANCE_M + travel
        if self._robot_near and needed < self.CLEARANCE_RANGE_M:
            nearest = self._clearance(needed)
            if nearest < needed and nearest - self.REST_CLEARANCE_M < travel:
                return False
        clearance = self._clearance(self.CLEARANCE_RANGE_M)
        self._robot_near = clearance < self.CLEARANCE_RANGE_M
        if clearance - self.REST_CLEARANCE_M < travel:
            return False
        if not self._resting:
            cable.stop()  # it hangs still from here
            self._resting = True
        self._rest_budget_m = clearance - self.REST_CLEARANCE_M - travel
        return True

    def push_cable(self) -> None:
        """Say that something other than the robot pushes the cable (a fault's external forces,
        verifier.trial.faults): the physics is stepped from the next tick on, until the cable
        hangs still again, though the robot is far from it."""
        self._pushed = True

    # How far _clearance looks (m): farther, the budget is just this (a longer look costs more
    # than it saves).
    CLEARANCE_RANGE_M = 0.06

    def _clearance(self, within: float) -> float:
        """The distance between the cable and the nearest part of the arm or the gripper (m), as
        their bodies stand; at most `within` (at most CLEARANCE_RANGE_M)."""
        nearest = within
        bodies = (self.gripper.body, self.arm.body)
        if self._resting:
            bodies = self._near_resting_cable(bodies)
        for body in bodies:
            points = self.client.getClosestPoints(self.cable.body, body, nearest)
            if points:
                nearest = min(nearest, *(point[8] for point in points))
        return nearest

    def _near_resting_cable(self, bodies: tuple[int, ...]) -> list[int]:
        """Those of `bodies` that may come within CLEARANCE_RANGE_M of the resting cable: a
        link's bounding box in the broadphase (which holds the link, and moves with it when it
        is placed) overlaps the cable's box widened by that range. A body outside is farther
        than the range from every point of the cable, which getClosestPoints would answer with
        nothing, at about seven times the cost of this question. The cable's bounds are taken
        once while it rests (`_resting_cable`: it does not move until it is stepped)."""
        resting = self._resting_cable()
        around = self.cable.radius_m + self.CLEARANCE_RANGE_M + 1e-6
        low, high = (resting.lo - around).tolist(), (resting.hi + around).tolist()
        near = self.client.getOverlappingObjects(low, high) or ()
        found = {item[0] for item in near}
        return [body for body in bodies if body in found]

    def _resting_cable(self) -> RestingCable:
        """The resting cable's centre line, taken once while it rests."""
        if self._resting_line is None:
            self._resting_line = RestingCable(self.cable.polyline())
        return self._resting_line

    def _stepped(self) -> None:
        """Say that the physics is about to be stepped: the settled cell is saved the first
        time (reset() comes back to it; not for a cell built `once`), the cable must hang still
        again before it rests, and what was taken of it while it rested is forgotten."""
        if not self._has_stepped and not self._once:
            self._settled = self.client.saveState()
        self._has_stepped = True
        self._resting = False
        self._resting_line = None

    def _follow_resting(
        self, start: np.ndarray, goal: np.ndarray, steps: int, axis_speed: np.ndarray
    ) -> None:
        """The robot's move from `start` to `goal` while the cable rests: the barriers look at
        each physics step's time from where the axes put the TCP then, as the stepped robot
        stands, and the robot is placed at `goal`, moving at the tick's speed, for the physics
        to take over from there."""
        dt = self.physics.dt_s
        t0 = self.time_s
        move = goal - start
        ats = [start + move * (k / steps) for k in range(1, steps + 1)]
        poses = [self.tcp_world(at) for at in ats]
        turns = np.array([pose[:3, :3] for pose in poses])
        places = np.array([pose[:3, 3] for pose in poses]) * MM
        # Which of the tick's poses may see the resting cable at all: one question for them all.
        crossing = self.sight.may_cross(self._resting_cable(), turns, places).tolist()
        for k, (r, p, may_cross) in enumerate(zip(turns, places, crossing, strict=True), 1):
            self.time_s = t0 + k * dt
            self._sense(r, p, may_cross)
        pose = poses[-1]
        if not np.array_equal(ats[-1], goal):  # the goal's axes, but for rounding
            pose = self.tcp_world(goal)
        joints = self._joints_at(pose)
        self.gripper.place(joints, (joints - self._joints_now) / (steps * dt))
        self.arm.place(goal, axis_speed)
        self._joints_now = joints

    # --- sensors and readings ----------------------------------------------------------------

    def _sense(
        self,
        r: np.ndarray | None = None,
        p: np.ndarray | None = None,
        may_cross: bool | None = None,
    ) -> None:
        """The barriers at the end of a physics step, the TCP turned by `r` at `p` (m, world;
        by default where the gripper stands); `may_cross` as BarrierSight.look's."""
        if r is None:
            r, p = self.gripper.tcp()
        seen, covered = self.sight.look(r, p, may_cross)
        dt = self.physics.dt_s
        before = self._seen_before if self._seen_before is not None else seen
        light = self.sight.light

        def light_at(u: float) -> float:
            """B1's excess gain at the share `u` of this step: the cable's place in the spot
            moves evenly from the last step's to this one's (a pulse comes every few ms, the
            light of a laser spot changes within less than a millimetre)."""
            if seen is None:
                return 0.0
            offset = before[0] + (seen[0] - before[0]) * u
            return light(offset, before[1] + (seen[1] - before[1]) * u)

        for switch in self.b1.sample(self.time_s, dt, light_at, dark=seen is None):
            self.switches.append(("B1", switch.time_s, switch.value))
        self._seen_before = seen
        switch = self.b2.sample(self.time_s, covered)
        if switch is not None:
            self.switches.append(("B2", switch.time_s, switch.value))
        self.trace.append((self.time_s, light_at(1.0), self.b1.on, covered, self.b2.on))

    def _watch_contacts(self) -> None:
        if self.cable is None:
            return
        arm = _touching(self.client.getContactPoints(bodyA=self.cable.body, bodyB=self.arm.body))
        if arm:
            self.arm_touched = True
            self._touch("arm", arm)
        contacts = self.client.getContactPoints(bodyA=self.cable.body, bodyB=self.gripper.body)
        touching = _touching(contacts)
        if not touching:
            return
        force: dict[int, float] = {}
        for contact in touching:
            force[contact[4]] = force.get(contact[4], 0.0) + contact[9]
        self.max_contact_force_n = max(self.max_contact_force_n, max(force.values()))
        self.force_trace.append((self.time_s, max(force.values())))
        jaws = [force[link] for link in Gripper.JAWS if link in force]
        if jaws and not self.gripper.closing:
            self.jaw_touched_before_grip = True
            self.jaw_touch_force_n = max(self.jaw_touch_force_n, *jaws)
            self._touch("jaws", [c for c in touching if c[4] in Gripper.JAWS])
        if Gripper.TCP in force:
            self.palm_touched = True
            self._touch("palm", [c for c in touching if c[4] == Gripper.TCP])

    def _touch(self, part: str, contacts: list) -> None:
        """Note a touch of the cable by `part` (jaws while open, palm, arm) at this step: its
        force (N) and how deep the contact went (mm, negative when they overlap), for
        verifier.cell.safety."""
        depth = min(c[8] for c in contacts) / MM
        self.touch_trace.append((self.time_s, part, sum(c[9] for c in contacts), depth))

    def cable_at(self, z_mm: float) -> tuple[float, float] | None:
        """Where the cable's axis crosses the height `z_mm` of the base frame: (x, y) in mm; None
        when it does not reach that height or the cell has no cable."""
        if self.cable is None:
            return None
        inverse = np.linalg.inv(self._base)
        # The base frame stands vertical (cell validation), so its heights are world heights.
        z_world = (self._base @ np.array([0.0, 0.0, z_mm, 1.0]))[2] * MM
        xy = self.cable.point_at_height(z_world)
        if xy is None:
            return None
        local = inverse @ np.array([xy[0] / MM, xy[1] / MM, z_world / MM, 1.0])
        return float(local[0]), float(local[1])

    def grasp(self) -> GraspState:
        """The cable against the gripper once the jaws have come to rest: held, lying in the
        prism, where it is."""
        self._settle_jaws()
        press = self._jaw_press()
        r, p = self.gripper.tcp()
        xy = self.cable.point_at_height(p[2]) if self.cable is not None else None
        in_jaws = None
        if xy is not None:
            local = r.T @ (np.array([xy[0], xy[1], p[2]]) - p) / MM
            in_jaws = (float(local[1]), float(local[2]))
        gap_mm = self.gripper.gap_m() / MM
        build = self.gripper.build
        depth = self.cell.gripper.jaw_depth
        # Between the jaws: within their faces, or within the V cut into each (a cable clamped
        # in the grooves has its axis up to the groove's depth behind a face).
        groove = build.v_depth_mm if self.gripper.shape == "prism" else 0.0
        between = (
            in_jaws is not None
            and abs(in_jaws[0]) < gap_mm / 2 + groove
            and abs(in_jaws[1]) < depth / 2
        )
        held = between and all(f >= build.hold_force_n for f in press.values())
        centred = in_jaws is not None and abs(in_jaws[1]) <= build.prism_tolerance_mm
        if self.gripper.shape == "flat":
            centred = (
                in_jaws is not None and abs(in_jaws[1]) <= depth / 2 - self.cell.cable.diameter / 2
            )
        base_xy = None
        if xy is not None:
            inverse = np.linalg.inv(self._base)
            local = inverse @ np.array([xy[0] / MM, xy[1] / MM, p[2] / MM, 1.0])
            base_xy = (float(local[0]), float(local[1]))
        return GraspState(
            held=held,
            in_prism=held and centred,
            cable_xy_mm=base_xy,
            cable_in_jaws_mm=in_jaws,
            jaw_gap_mm=gap_mm,
            max_contact_force_n=self.max_contact_force_n,
            jaw_touched_before_grip=self.jaw_touched_before_grip,
            jaw_touch_force_n=self.jaw_touch_force_n,
            palm_touched=self.palm_touched,
            arm_touched=self.arm_touched,
        )

    # The contact forces of a clamped capsule flicker from one step to the next (0 N in one,
    # 4 N in the next), so one reading cannot say whether a jaw presses: the jaws' normal force
    # is the mean over this many physics steps, the gripper and the robot holding still.
    PRESS_WINDOW_STEPS = 10

    def _step_holding(self) -> None:
        """One physics step after the program has ended: the robot and the jaws keep their
        commands, the cable its bending springs."""
        self._stepped()
        self.cable.apply_bending()
        self.client.stepSimulation()

    def _settle_jaws(self, longest_s: float = 0.5) -> None:
        """Step on, the robot holding still, until the jaws stop moving: a cable wedged across
        them is still being pressed into the V when the program ends, as an operator watching
        the cell would see; the verdict looks at the grasp once it is done."""
        if self.cable is None:
            return
        still = 0
        gap = self.gripper.gap_m()
        for _ in range(round(longest_s / self.physics.dt_s)):
            self._step_holding()
            now = self.gripper.gap_m()
            still = still + 1 if abs(now - gap) < 1e-5 else 0  # 2.5 mm/s: at rest
            gap = now
            if still >= 5:
                return

    def _jaw_press(self) -> dict[int, float]:
        """The mean normal force (N) of each jaw on the cable over PRESS_WINDOW_STEPS steps."""
        press = {link: 0.0 for link in Gripper.JAWS}
        if self.cable is None:
            return press
        n = self.PRESS_WINDOW_STEPS
        for _ in range(n):
            self._step_holding()
            for contact in self.client.getContactPoints(
                bodyA=self.cable.body, bodyB=self.gripper.body
            ):
                if contact[4] in press:
                    press[contact[4]] += contact[9] / n
        return press

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        self.client.disconnect()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _touching(contacts) -> list:
    """The contact points that touch: PyBullet also reports pairs within its collision margin."""
    return [c for c in contacts if c[8] <= 0.0 or c[9] > 0.0]


def _matrix(frame: Frame) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = np.array(frame.rotation)
    m[:3, 3] = frame.position
    return m
