"""The ideal cell: the barriers of a cell file seeing a straight vertical cable, without physics.

`krlgen run --cell` uses it, and so do the tests of the skill's logic and the interpreter's
benchmark. The cable hangs straight down from the fixture and never moves; B1 switches when the
cable's line lies on its line of sight within its range (a spot of `spot_mm` around the axis),
B2 while the cable's centre is within the cable's radius of the beam between the jaws. The
barriers' response time, the cable's swing and its shape are the physical cell's (`krlgen verify`).
The gripper's feedback inputs, where the cell has them, follow the valves at once.
"""

from __future__ import annotations

import math

from krlgen.model.cell import Cell
from krlgen.model.frames import rotate
from verifier.controller.kinematics import tcp_pose


class IdealCell:
    """Drives B1's and B2's inputs of `cell` from the robot's pose, once per tick."""

    def __init__(
        self,
        cell: Cell,
        cable_xy: tuple[float, float] | None = "fixture",
        diameter_mm: float | None = None,
        b2_works: bool = True,
        spot_mm: float = 2.0,
    ):
        self.cell = cell
        if cable_xy == "fixture":
            cable_xy = (cell.gallows.fixture.x, cell.gallows.fixture.y)
        self.cable = cable_xy
        self.radius = (cell.cable.diameter if diameter_mm is None else diameter_mm) / 2
        self.b2_works = b2_works
        self.closed = False  # the jaws, open at the start
        self.spot = spot_mm / 2
        b1 = cell.barriers.b1
        eta, xi = cell.eta, cell.xi
        offset = (
            b1.offset.eta * eta[0] + b1.offset.xi * xi[0],
            b1.offset.eta * eta[1] + b1.offset.xi * xi[1],
            b1.offset.z,
        )
        a = math.radians(b1.alpha)
        sight = (
            math.cos(a) * xi[0] - math.sin(a) * xi[1],
            math.sin(a) * xi[0] + math.cos(a) * xi[1],
            0.0,
        )
        # B1 is fixed to the gripper: its place and line of sight in the TCP's frame.
        start = cell.skill.start.frame.rotation
        transpose = tuple(tuple(start[j][i] for j in range(3)) for i in range(3))
        self.lens_tool = rotate(transpose, offset)
        self.sight_tool = rotate(transpose, sight)
        self.base = cell.robot.base.frame
        self.tool = cell.robot.tool.frame

    def barriers(self, model, axes) -> tuple[bool, bool]:
        """What B1 and B2 detect with the robot at `axes`."""
        if self.cable is None:
            return False, False
        pose = tcp_pose(model, axes, self.base, self.tool)
        r = pose.rotation
        lens = pose.apply(self.lens_tool)
        sight = rotate(r, self.sight_tool)
        wx, wy = self.cable[0] - lens[0], self.cable[1] - lens[1]
        along = wx * sight[0] + wy * sight[1]
        across = abs(wx * sight[1] - wy * sight[0])
        b1 = self.cell.barriers.b1
        sees = b1.range_min <= along <= b1.range_max and across <= self.radius + self.spot
        approach, closing = rotate(r, (0.0, 0.0, 1.0)), rotate(r, (0.0, 1.0, 0.0))
        beam = pose.apply((0.0, 0.0, self.cell.barriers.b2.offset_xi))
        cx, cy = self.cable[0] - beam[0], self.cable[1] - beam[1]
        blocked = (
            self.b2_works
            and abs(cx * approach[0] + cy * approach[1]) <= self.radius
            and abs(cx * closing[0] + cy * closing[1]) <= self.cell.gripper.aperture / 2
        )
        return sees, blocked

    def __call__(self, controller) -> None:
        sees, blocked = self.barriers(controller.model, controller.main_run.axes)
        io = self.cell.io
        for index, detected, active in (
            (io.b1_in, sees, io.b1_active),
            (io.b2_in, blocked, io.b2_active),
        ):
            value = detected if active == "high" else not detected
            if controller.physical_input(index) != value:
                controller.set_input(index, value)
        # The ideal gripper's jaws follow its valves at once; its feedback inputs say so.
        opening = controller.outputs[io.gripper_open_out]
        if opening != controller.outputs[io.gripper_close_out]:
            self.closed = not opening
        for index, value in (
            (io.gripper_opened_in, not self.closed),
            (io.gripper_closed_in, self.closed),
        ):
            if index is not None and controller.physical_input(index) != value:
                controller.set_input(index, value)
