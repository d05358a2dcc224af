"""The gripper of the physical cell: housing, palm and two prismatic jaws (V prism or flat) of the
cell's aperture and jaw depth, closed and opened by the controller's outputs over the closing time
with the force limit.

The gripper rides on a position-controlled gantry (three slides and three turns about the world
axes) that carries its TCP along the controller's `tcp_pose`: the
reduced-coordinate slides track a path without yielding to the cable, which is what the grasp
physics needs; the arm (verifier.cell.arm) follows the same axes beside it. World frame: the robot
foot, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from krlgen.model.cell import Cell
from verifier.cell.bullet import BulletClient, matrix_from_quaternion, pb, quaternion_from_matrix
from verifier.cell.cable import CABLE_GROUP, SOLID_GROUP

MM = 0.001


@dataclass(frozen=True)
class GripperBuild:
    """The gripper's shape and drive beyond the cell file's aperture, jaw depth, closing time and
    force limit (mm, kg, N)."""

    jaw_height_mm: float = 30.0  # along the cable
    jaw_thickness_mm: float = 8.0
    v_depth_mm: float = 6.0  # how deep the 90 deg V groove is cut into each jaw's face
    palm_thickness_mm: float = 10.0
    housing_width_mm: float = 50.0  # the body between the flange and the palm
    jaw_mass_kg: float = 0.05
    jaw_friction: float = 1.2  # calibrated on E1 (docs/experiments.md)
    gantry_force: float = 5000.0  # N or N m: the robot does not yield to the cable
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    hold_force_n: float = 0.5  # a jaw with less normal force on the cable does not hold it
    prism_tolerance_mm: float = 2.5  # the cable's axis this close to the prism's apex lies in it
    # The feedback inputs (io.gripper_opened_in, io.gripper_closed_in): two reed switches on the
    # cylinder. "Open" while each jaw is within opened_switch_mm of its open end; "closed" once
    # each has moved closed_switch_mm from it, which a jaw pressing on the cable has (it sits in
    # the V) and so has one closed on nothing. Between the two neither switch is on.
    opened_switch_mm: float = 2.0
    closed_switch_mm: float = 3.0


class Gripper:
    """The gantry with the gripper on it: links 0-2 slides x, y, z, 3-5 turns about z, y, x,
    6 the TCP (palm and housing), 7 and 8 the jaws. `visual` as the cable's (Cable)."""

    TCP = 6
    JAWS = (7, 8)

    def __init__(
        self,
        client: BulletClient,
        cell: Cell,
        build: GripperBuild,
        start_rotation: np.ndarray,
        visual: int = -1,
    ):
        self.client = client
        self.build = build
        g = cell.gripper
        self.aperture_m = g.aperture * MM
        self.stroke_m = self.aperture_m / 2 - 1e-4  # faces nearly touching when closed empty
        self.closing_speed = self.aperture_m / 2 / g.closing_time
        self.force_limit = g.force_limit
        self.shape = g.jaw_shape
        depth = g.jaw_depth * MM
        height, thick = build.jaw_height_mm * MM, build.jaw_thickness_mm * MM
        palm_t = build.palm_thickness_mm * MM
        half_width = self.aperture_m / 2 + thick
        flange_z = -cell.robot.tool.z * MM  # the TCP frame's z of the flange, roughly
        housing_len = max(0.01, -depth / 2 - palm_t - flange_z)
        hw = build.housing_width_mm * MM / 2
        palm = client.createCollisionShapeArray(
            [pb.GEOM_BOX, pb.GEOM_BOX],
            halfExtents=[[height / 2, half_width, palm_t / 2], [hw, hw, housing_len / 2]],
            collisionFramePositions=[
                [0, 0, -depth / 2 - palm_t / 2],
                [0, 0, -depth / 2 - palm_t - housing_len / 2],
            ],
        )
        jaw = self._jaw_shape(depth, height, thick)
        dummy = [-1] * 6
        q0 = quaternion_from_matrix(start_rotation)
        flip = pb.getQuaternionFromEuler([math.pi, 0, 0])  # the second jaw: turned about x
        self.body = client.createMultiBody(
            baseMass=0,
            basePosition=[0, 0, 0],
            linkMasses=[1.0] * 6 + [0.5, build.jaw_mass_kg, build.jaw_mass_kg],
            linkCollisionShapeIndices=dummy + [palm, jaw, jaw],
            linkVisualShapeIndices=[visual] * 9,
            linkPositions=[[0, 0, 0]] * 7
            + [[0, self.aperture_m / 2, 0], [0, -self.aperture_m / 2, 0]],
            linkOrientations=[[0, 0, 0, 1]] * 6 + [list(q0), [0, 0, 0, 1], list(flip)],
            linkInertialFramePositions=[[0, 0, 0]] * 9,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 9,
            linkParentIndices=[0, 1, 2, 3, 4, 5, 6, 7, 7],
            linkJointTypes=[pb.JOINT_PRISMATIC] * 3
            + [pb.JOINT_REVOLUTE] * 3
            + [pb.JOINT_FIXED, pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC],
            linkJointAxis=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0]]
            + [[0, 0, 1], [0, -1, 0], [0, -1, 0]],
        )
        # linkParentIndices are 1-based (0 = the base): the jaws hang on link 6, the TCP.
        for link in range(6):
            client.changeDynamics(self.body, link, localInertiaDiagonal=[0.01] * 3)
        for link in self.JAWS:
            client.changeDynamics(
                self.body,
                link,
                jointLowerLimit=0.0,
                jointUpperLimit=self.stroke_m,
                lateralFriction=build.jaw_friction,
            )
        for link in range(-1, 9):
            client.setCollisionFilterGroupMask(
                self.body, link, SOLID_GROUP, SOLID_GROUP | CABLE_GROUP
            )
        self.closing = False
        # The gantry's joints and its drive's constant settings, built once: drive() runs every
        # physics step.
        self._gantry = list(range(6))
        self._gantry_drive = {
            "forces": [build.gantry_force] * 6,
            "positionGains": [build.position_gain] * 6,
            "velocityGains": [build.velocity_gain] * 6,
        }

    def _jaw_shape(self, depth: float, height: float, thick: float) -> int:
        """One jaw in its own frame: the face in the plane y = 0, the body at y > 0, the approach
        along z. A prism jaw has a 90 deg V groove, apex at z = 0, between two flat lands."""
        if self.shape == "flat":
            return self.client.createCollisionShape(
                pb.GEOM_BOX,
                halfExtents=[height / 2, thick / 2, depth / 2],
                collisionFramePosition=[0, thick / 2, 0],
            )
        g = min(self.build.v_depth_mm * MM, depth / 2 - 0.002, thick - 0.001)
        land = (depth / 2 - g) / 2
        plate = thick / 2
        flank = math.sqrt(2) * g / 2 + plate / 2  # half length, closing the corners
        s = math.sqrt(0.5)
        return self.client.createCollisionShapeArray(
            [pb.GEOM_BOX] * 4,
            halfExtents=[[height / 2, thick / 2, land]] * 2 + [[height / 2, plate / 2, flank]] * 2,
            collisionFramePositions=[
                [0, thick / 2, g + land],
                [0, thick / 2, -g - land],
                [0, g / 2 + s * plate / 2, g / 2 + s * plate / 2],
                [0, g / 2 + s * plate / 2, -g / 2 - s * plate / 2],
            ],
            collisionFrameOrientations=[
                [0, 0, 0, 1],
                [0, 0, 0, 1],
                list(pb.getQuaternionFromEuler([math.pi / 4, 0, 0])),
                list(pb.getQuaternionFromEuler([-math.pi / 4, 0, 0])),
            ],
        )

    def place(self, joints: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Put the gantry at `joints`, at rest or moving at `velocities` (before a trial, or
        after the cell has not stepped: moved there, it would overshoot)."""
        velocities = np.zeros(6) if velocities is None else velocities
        self.client.resetJointStatesMultiDof(
            self.body,
            self._gantry,
            targetValues=np.asarray(joints, dtype=float).reshape(-1, 1).tolist(),
            targetVelocities=np.asarray(velocities, dtype=float).reshape(-1, 1).tolist(),
        )
        self.drive(joints, velocities)

    def jaws_at_rest(self) -> bool:
        """Whether both jaws stand still at the end of their travel that the valves command."""
        target = self.stroke_m if self.closing else 0.0
        return all(
            abs(q - target) <= 1e-4 and abs(v) <= 1e-4
            for q, v, *_ in self.client.getJointStates(self.body, self.JAWS)
        )

    def drive(self, joints: np.ndarray, velocities: np.ndarray) -> None:
        """The gantry's targets for the next physics step."""
        self.client.setJointMotorControlArray(
            self.body,
            self._gantry,
            pb.POSITION_CONTROL,
            targetPositions=np.asarray(joints, dtype=float).tolist(),
            targetVelocities=np.asarray(velocities, dtype=float).tolist(),
            **self._gantry_drive,
        )

    def command(self, closing: bool) -> None:
        """The valves: the jaws travel to closed (or open) at the closing speed, pressing with at
        most the force limit."""
        self.closing = closing
        for link in self.JAWS:
            self.client.setJointMotorControl2(
                self.body,
                link,
                pb.POSITION_CONTROL,
                targetPosition=self.stroke_m if closing else 0.0,
                force=self.force_limit,
                maxVelocity=self.closing_speed,
            )

    def feedback(self) -> tuple[bool, bool]:
        """The reed switches of the cylinder: (open, closed), see GripperBuild."""
        q = [state[0] for state in self.client.getJointStates(self.body, self.JAWS)]
        opened = all(travel <= self.build.opened_switch_mm * MM for travel in q)
        closed = all(travel >= self.build.closed_switch_mm * MM for travel in q)
        return opened, closed

    def gap_m(self) -> float:
        """The distance between the jaws' faces."""
        q = [state[0] for state in self.client.getJointStates(self.body, self.JAWS)]
        return self.aperture_m - q[0] - q[1]

    def tcp(self) -> tuple[np.ndarray, np.ndarray]:
        """The measured TCP: rotation matrix and position (m) in the world."""
        state = self.client.getLinkState(self.body, self.TCP, computeForwardKinematics=1)
        r = matrix_from_quaternion(state[5])
        return r, np.array(state[4])
