"""The KR 15 of the physical cell: a PyBullet multibody built from the controller's robot model,
following the controller's axes every physics step.

The links are primitive shapes (boxes and cylinders) on the joint chain of `verifier.controller.kinematics`
(`link_joint_origins`, `LINK_JOINT_AXES`): joint value = KUKA axis angle, so the multibody's
joint positions are the controller's axes in radians and its flange link is `flange_pose`. The
joints are position-controlled with a force no contact can overcome, as the gantry that carries
the gripper (verifier.cell.gripper) is; both follow the same interpolated axes, so the gripper's
housing stands on the arm's flange. The arm is in its own collision group that meets only the
cable (verifier.cell.cable.ARM_GROUP): it cannot push the gripper or the gallows about, the barriers'
rays do not see it, and it touches the cable only when it really strikes it. World frame: the
robot foot ($WORLD = $ROBROOT), in metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from krlgen.model.robot import RobotModel
from verifier.cell.bullet import BulletClient, bounds_corners, matrix_from_quaternion, pb
from verifier.cell.cable import ARM_GROUP, CABLE_GROUP
from verifier.controller.kinematics import LINK_JOINT_AXES, link_joint_origins

MM = 0.001
_ALONG_X = pb.getQuaternionFromEuler([0.0, math.pi / 2, 0.0])  # a cylinder's z turned onto x
_ALONG_Y = pb.getQuaternionFromEuler([math.pi / 2, 0.0, 0.0])
_UPRIGHT = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class ArmBuild:
    """The arm's primitive shapes and drive (mm, kg, N m): rough KR 16-size outlines, not data."""

    foot_radius_mm: float = 180.0
    foot_height_mm: float = 350.0  # the fixed foot; the carousel (A1) turns above it
    carousel_radius_mm: float = 150.0
    upper_arm_width_mm: float = 140.0  # across the arm plane (along A2's axis)
    upper_arm_depth_mm: float = 170.0  # in the arm plane
    joint_radius_mm: float = 110.0  # the A2 and A3 housings
    forearm_radius_mm: float = 65.0
    wrist_radius_mm: float = 50.0  # A5's housing and A6's
    flange_radius_mm: float = 50.0
    flange_thickness_mm: float = 10.0
    link_mass_kg: float = 5.0
    joint_force: float = 1.0e5  # N m: the arm does not yield to the cable
    position_gain: float = 0.3
    velocity_gain: float = 1.0


DEFAULT_ARM = ArmBuild()


class Arm:
    """The robot multibody: links 0-5 turn with A1..A6, link 6 is the FLANGE (its z axis out of
    the flange, as KUKA's FLANGE frame). `visual` as the cable's (Cable)."""

    FLANGE = 6

    def __init__(
        self,
        client: BulletClient,
        model: RobotModel,
        build: ArmBuild = DEFAULT_ARM,
        visual: int = -1,
    ):
        self.client = client
        self.model = model
        self.build = build
        shapes = [self._shape(parts) for parts in self._outlines()]
        origins = [[v * MM for v in o] for o in link_joint_origins(model)]
        flange_turn = pb.getQuaternionFromEuler([0.0, math.pi / 2, 0.0])  # FLANGE = link 6 Ry(90)
        self.body = client.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=shapes[0],
            baseVisualShapeIndex=visual,
            basePosition=[0, 0, 0],
            linkMasses=[build.link_mass_kg] * 7,
            linkCollisionShapeIndices=shapes[1:],
            linkVisualShapeIndices=[visual] * 7,
            linkPositions=origins,
            linkOrientations=[list(_UPRIGHT)] * 6 + [list(flange_turn)],
            linkInertialFramePositions=[[0, 0, 0]] * 7,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 7,
            linkParentIndices=[0, 1, 2, 3, 4, 5, 6],
            linkJointTypes=[pb.JOINT_REVOLUTE] * 6 + [pb.JOINT_FIXED],
            linkJointAxis=[list(a) for a in LINK_JOINT_AXES] + [[0, 0, 1]],
        )
        for link in range(-1, 7):
            client.setCollisionFilterGroupMask(self.body, link, ARM_GROUP, CABLE_GROUP)
        self.joints = list(range(6))
        self._drive = {  # the drive's constant settings, built once: drive() runs every step
            "forces": [build.joint_force] * 6,
            "positionGains": [build.position_gain] * 6,
            "velocityGains": [build.velocity_gain] * 6,
        }

    def _outlines(self) -> list[list[tuple]]:
        """The shapes of the foot and of each link in its own frame (m): ("box", centre, half
        extents, orientation) or ("cylinder", centre, radius, length, orientation)."""
        m, b = self.model, self.build
        h, a1 = m.shoulder_height_mm * MM, m.shoulder_offset_mm * MM
        upper, off = m.upper_arm_mm * MM, m.forearm_offset_mm * MM
        fore, d = m.forearm_mm * MM, m.wrist_to_flange_mm * MM
        foot_h = min(b.foot_height_mm * MM, h / 2)
        carousel_h = h - foot_h
        jr, fr, wr = b.joint_radius_mm * MM, b.forearm_radius_mm * MM, b.wrist_radius_mm * MM
        width, depth = b.upper_arm_width_mm * MM, b.upper_arm_depth_mm * MM
        flange_t = b.flange_thickness_mm * MM
        forearm_from, forearm_to = jr, fore - 1.5 * wr  # between the A3 housing and the wrist
        a6_from = wr
        return [
            [("cylinder", (0, 0, foot_h / 2), b.foot_radius_mm * MM, foot_h, _UPRIGHT)],
            [  # A1: the carousel up to the A2 height, and the shoulder out to A2
                (
                    "cylinder",
                    (0, 0, -carousel_h / 2),
                    b.carousel_radius_mm * MM,
                    carousel_h,
                    _UPRIGHT,
                ),
                ("box", (a1 / 2, 0, 0), (a1 / 2, width / 2, depth / 2), _UPRIGHT),
            ],
            [  # A2: the upper arm, A2 to A3, with the A2 housing
                ("box", (upper / 2, 0, 0), (upper / 2, width / 2, depth / 2), _UPRIGHT),
                ("cylinder", (0, 0, 0), jr, width + 0.02, _ALONG_Y),
            ],
            [("cylinder", (0, 0, -off / 2), jr, width, _ALONG_Y)],  # A3: the elbow housing
            [  # A4: the forearm along its axis up to the wrist's fork
                (
                    "cylinder",
                    ((forearm_from + forearm_to) / 2, 0, 0),
                    fr,
                    max(0.01, forearm_to - forearm_from),
                    _ALONG_X,
                )
            ],
            [("box", (0, 0, 0), (wr, wr, wr), _UPRIGHT)],  # A5: the wrist around the wrist point
            [  # A6: from the wrist out to the flange
                ("cylinder", ((a6_from + d) / 2, 0, 0), wr, max(0.005, d - a6_from), _ALONG_X)
            ],
            [  # FLANGE: the mounting disc, behind the flange plane
                ("cylinder", (0, 0, -flange_t / 2), b.flange_radius_mm * MM, flange_t, _UPRIGHT)
            ],
        ]

    def _shape(self, parts: list[tuple]) -> int:
        """One compound collision shape of `parts` (see `_outlines`)."""
        types, radii, halves, lengths, positions, orientations = [], [], [], [], [], []
        for kind, centre, *size, orientation in parts:
            if kind == "box":
                types.append(pb.GEOM_BOX)
                radii.append(0.0)
                halves.append(list(size[0]))
                lengths.append(0.0)
            else:
                types.append(pb.GEOM_CYLINDER)
                radii.append(size[0])
                halves.append([0.0, 0.0, 0.0])
                lengths.append(size[1])
            positions.append(list(centre))
            orientations.append(list(orientation))
        return self.client.createCollisionShapeArray(
            types,
            radii=radii,
            halfExtents=halves,
            lengths=lengths,
            collisionFramePositions=positions,
            collisionFrameOrientations=orientations,
        )

    def place(self, axes_deg: Sequence[float], speeds_deg_s: Sequence[float] = (0.0,) * 6) -> None:
        """Put the arm at `axes_deg`, at rest or turning at `speeds_deg_s` (before a trial, or
        after the cell has not stepped)."""
        self.client.resetJointStatesMultiDof(
            self.body,
            self.joints,
            targetValues=[[math.radians(q)] for q in axes_deg],
            targetVelocities=[[math.radians(v)] for v in speeds_deg_s],
        )
        self.drive(axes_deg, speeds_deg_s)

    def drive(self, axes_deg: Sequence[float], velocities_deg_s: Sequence[float]) -> None:
        """The joints' targets for the next physics step: the axes (deg) and their speeds (deg/s)."""
        self.client.setJointMotorControlArray(
            self.body,
            self.joints,
            pb.POSITION_CONTROL,
            targetPositions=[math.radians(q) for q in axes_deg],
            targetVelocities=[math.radians(v) for v in velocities_deg_s],
            **self._drive,
        )

    def axes_deg(self) -> tuple[float, ...]:
        """The measured joint positions, as KUKA axis angles in degrees."""
        states = self.client.getJointStates(self.body, self.joints)
        return tuple(math.degrees(s[0]) for s in states)

    def reach_m(self, carried: np.ndarray) -> np.ndarray:
        """For each of A1..A6, a distance from its axis beyond which no point of the arm that it
        turns lies, in any pose, nor any of the points `carried` (m, in the FLANGE frame: what
        the flange carries): the robot's points move by at most the sum of each axis' turn (rad)
        times this. Each link's shapes lie in the box of its broadphase bounds, taken into the
        link's own frame once (the FLANGE's, with what it carries, into A6's: it is fixed to
        it). From axis i a point of link i lies at its own distance from the axis; a point of a
        later link j no farther than the next joint's distance from the axis plus the joints'
        distances along the chain to link j plus the point's from link j's joint (the triangle
        inequality)."""
        last = self.FLANGE - 1  # A6's link, which carries the FLANGE
        origins = [np.array(o) * MM for o in link_joint_origins(self.model)]
        axes = [np.array(a, dtype=float) for a in LINK_JOINT_AXES]
        poses = [self.link_pose(link) for link in range(self.FLANGE + 1)]
        own = [  # each link's bounding box corners in its own frame
            (bounds_corners(self.client, self.body, link) - pose[:3, 3]) @ pose[:3, :3]
            for link, pose in enumerate(poses)
        ]
        flange = np.linalg.inv(poses[last]) @ poses[self.FLANGE]
        fixed = np.vstack([own[self.FLANGE], carried]) @ flange[:3, :3].T + flange[:3, 3]
        own[last] = np.vstack([own[last], fixed])
        reach = np.zeros(6)
        for i in range(6):
            along = own[i] @ axes[i]
            nearest = float(np.sqrt(np.max(np.sum(own[i] ** 2, axis=1) - along**2)))
            chain = 0.0
            for j in range(i + 1, last + 1):
                step = origins[j]
                if j == i + 1:  # the next joint: its distance from the axis
                    step = step - (step @ axes[i]) * axes[i]
                chain += float(np.linalg.norm(step))
                nearest = max(nearest, chain + float(np.linalg.norm(own[j], axis=1).max()))
            reach[i] = nearest
        return reach

    def link_pose(self, link: int) -> np.ndarray:
        """The measured frame of `link` (0-5 = A1..A6, 6 = FLANGE) in the world, 4x4, m."""
        state = self.client.getLinkState(self.body, link, computeForwardKinematics=1)
        pose = np.eye(4)
        pose[:3, :3] = matrix_from_quaternion(state[5])
        pose[:3, 3] = state[4]
        return pose
