"""The hanging cable of the physical cell: a PyBullet chain of capsules with bending springs.

The model is the one measured as stable and fast enough (docs/sources.md, "PyBullet"): N capsules
joined by spherical joints, the top joint clamped to the gallows' fixture; a spring-damper torque
per joint pulls towards the plastic rest shape, which is built into the joints' frames
(`linkOrientations`), so zero joint rotation is the rest shape. The default spherical motors are
switched off first (they make stepping about 20 times slower), the rotational inertia is raised
isotropically (the springs are unstable otherwise) and set in its own `changeDynamics` call
(damping set in the same call drops it). Units: SI (m, kg, s, rad).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from verifier.cell.bullet import BulletClient, matrix_from_quaternion, pb

# Collision groups: the barriers' rays see only what is in CABLE_GROUP (not the gripper). The robot
# arm (ARM_GROUP) collides with the cable only, never with the gripper or the gallows it passes.
CABLE_GROUP = 0b10
SOLID_GROUP = 0b01
ARM_GROUP = 0b100

GRAVITY_M_S2 = 9.81  # the cell's gravity, straight down (-z)


@dataclass(frozen=True)
class CableModel:
    """How the cable of the cell file is discretised and damped (not properties of the cable)."""

    links: int = 20  # 35 mm segments for 0.7 m; at most 30 per multibody (PyBullet)
    inertia_scale: float = 100.0  # x100 is the minimum stable at N=20, 4 ms
    # The fastest a joint's bending spring may swing, sqrt(k / I) (rad/s), for the explicit
    # springs to stay stable in 4 ms steps: cable form C's (EI 0.02 N m^2, 0.2 kg/m, 12 mm) at
    # x100, the fastest measured stable; form A at EI 0.05 N m^2 (119 rad/s) is not. A stiffer
    # or lighter cable gets its links' rotational inertia raised further, to this.
    max_spring_rad_s: float = 85.0
    damping_ratio: float = 0.5  # zeta of each joint's spring-damper
    friction: float = 0.6  # lateral friction of the cable's surface
    link_damping: float = 0.04  # PyBullet's linear/angular damping of the links
    settle_s: float = 1.5  # simulated settling time (kinetic damping)


DEFAULT_MODEL = CableModel()


@dataclass(frozen=True)
class CableShape:
    """One cable as the seed drew it: where it hangs and how it is bent (SI)."""

    fixture_m: tuple[float, float, float]  # the clamped top end, world frame
    bend_rad: float  # plastic bend over the whole length
    bend_heading_rad: float  # horizontal direction (world, from +X) the bend turns the cable to


class Cable:
    """The cable multibody in a PyBullet client; `apply_bending` must run before every step.
    `visual`: the links' visual shape (-1: drawn from the capsules; bullet.placeholder_visual
    where nothing renders the cell)."""

    def __init__(
        self,
        client: BulletClient,
        shape: CableShape,
        length_m: float,
        diameter_m: float,
        mass_per_length: float,
        bending_stiffness: float,
        model: CableModel = DEFAULT_MODEL,
        visual: int = -1,
    ):
        self.client = client
        self.shape = shape
        self.model = model
        n = model.links
        self.n = n
        self.segment_m = seg = length_m / n
        self.radius_m = r = diameter_m / 2
        self.segment_mass = m = mass_per_length * seg
        # The capsule's cylinder spans the segment, its end spheres are centred on the joints:
        # neighbours overlap there (no self-collision inside a multibody), the surface is closed.
        collision = client.createCollisionShape(
            pb.GEOM_CAPSULE, radius=r, height=seg, collisionFramePosition=[0, 0, -seg / 2]
        )
        heading = shape.bend_heading_rad
        axis = (math.sin(heading), -math.cos(heading), 0.0)  # turns "down" towards the heading
        self._bend_axis = axis
        self._per_joint_rad = per_joint = shape.bend_rad / max(1, n - 1)
        bent = pb.getQuaternionFromAxisAngle(axis, per_joint)
        # The top joint stands vertical (the plug is clamped); the bend is spread over the rest.
        self.body = client.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=-1,
            basePosition=list(shape.fixture_m),
            linkMasses=[m] * n,
            linkCollisionShapeIndices=[collision] * n,
            linkVisualShapeIndices=[visual] * n,
            linkPositions=[[0, 0, 0]] + [[0, 0, -seg]] * (n - 1),
            linkOrientations=[[0, 0, 0, 1]] + [list(bent)] * (n - 1),
            linkInertialFramePositions=[[0, 0, -seg / 2]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=list(range(n)),
            linkJointTypes=[pb.JOINT_SPHERICAL] * n,
            linkJointAxis=[[0, 0, 1]] * n,
        )
        self.joints = list(range(n))
        client.setJointMotorControlMultiDofArray(
            self.body,
            self.joints,
            pb.POSITION_CONTROL,
            targetPositions=[[0, 0, 0, 1]] * n,
            forces=[[0, 0, 0]] * n,
        )
        bending_inertia = m * (3 * r * r + seg * seg) / 12
        inertia = model.inertia_scale * bending_inertia  # twist raised to bending too
        # A spring that would swing faster than max_spring_rad_s (stiff or light cables) gets
        # the inertia that slows it to that; the samples' cables keep the scale's.
        k = bending_stiffness / seg
        inertia = max(inertia, k / model.max_spring_rad_s**2 - m * (seg / 2) ** 2)
        for link in self.joints:
            client.changeDynamics(self.body, link, localInertiaDiagonal=[inertia] * 3)
            client.changeDynamics(
                self.body,
                link,
                lateralFriction=model.friction,
                linearDamping=model.link_damping,
                angularDamping=model.link_damping,
            )
            client.setCollisionFilterGroupMask(
                self.body, link, CABLE_GROUP, CABLE_GROUP | SOLID_GROUP | ARM_GROUP
            )
        self.stiffness = k  # EI / l per joint
        # Effective inertia of a segment swinging about its joint: the raised own inertia plus
        # the point mass at half a segment.
        i_eff = inertia + m * (seg / 2) ** 2
        self.damping = 2 * model.damping_ratio * math.sqrt(self.stiffness * i_eff)
        # At rest: the links' mean speed below 1 mm/s (kinetic_energy, J).
        self.rest_energy = 0.5 * m * n * 0.001**2

    def apply_bending(self) -> None:
        """Set each joint's spring-damper torque from its rotation away from the rest shape."""
        states = self.client.getJointStatesMultiDof(self.body, self.joints)
        k, c = self.stiffness, self.damping
        sqrt, atan2 = math.sqrt, math.atan2
        torques = []
        for (x, y, z, w), (vx, vy, vz), _, _ in states:  # and the reaction, the torque
            s = sqrt(x * x + y * y + z * z)
            if s < 1e-12:
                f = 2.0
            else:
                if w < 0:  # the shorter way round
                    x, y, z, w = -x, -y, -z, -w
                f = 2.0 * atan2(s, w) / s
            kf = -k * f  # the torque is -k f (x, y, z) - c v: f (x, y, z) is the rotation vector
            torques.append([kf * x - c * vx, kf * y - c * vy, kf * z - c * vz])
        self.client.setJointMotorControlMultiDofArray(
            self.body, self.joints, pb.TORQUE_CONTROL, forces=torques
        )

    def kinetic_energy(self) -> float:
        """Translational kinetic energy of the links (J), for kinetic damping."""
        states = self.client.getLinkStates(self.body, self.joints, computeLinkVelocity=1)
        return (
            0.5
            * self.segment_mass
            * sum(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] for v in (s[6] for s in states))
        )

    def stop(self) -> None:
        """Zero every joint velocity, keeping the shape (one step of kinetic damping)."""
        states = self.client.getJointStatesMultiDof(self.body, self.joints)
        self.client.resetJointStatesMultiDof(
            self.body,
            self.joints,
            targetValues=[list(s[0]) for s in states],
            targetVelocities=[[0.0, 0.0, 0.0]] * self.n,
        )

    def hang_still(self) -> bool:
        """Put the cable where it hangs at rest: the joints at the static equilibrium of the
        springs and gravity (`hanging_bend`), every velocity zero. The rest shape is bent in one
        vertical plane (about a horizontal axis, the top joint vertical) and gravity lies in that
        plane, so the equilibrium lies in it too: one angle per joint, about the bend's axis.
        Whether the solve converged; where it did not, the cable is left as the solve's last
        estimate, which is lower in energy than the rest shape, for settling to finish."""
        k = self.stiffness
        rest = np.full(self.n, self._per_joint_rad)
        rest[0] = 0.0  # the top joint: the plug stands vertical
        turns, solved = hanging_bend(rest, k, self.segment_m, self.segment_mass * GRAVITY_M_S2)
        self.client.resetJointStatesMultiDof(
            self.body,
            self.joints,
            targetValues=[pb.getQuaternionFromAxisAngle(self._bend_axis, t) for t in turns],
            targetVelocities=[[0.0, 0.0, 0.0]] * self.n,
        )
        return solved

    def polyline(self) -> np.ndarray:
        """The cable's centre line (m, world): the fixture, every joint and the free end."""
        states = self.client.getLinkStates(self.body, self.joints, computeForwardKinematics=1)
        points = [s[4] for s in states]  # joint 0 is at the fixture
        last = matrix_from_quaternion(states[-1][5])
        points.append(tuple(np.array(states[-1][4]) + last @ (0.0, 0.0, -self.segment_m)))
        return np.array(points, dtype=float)

    def point_at_height(self, z_m: float) -> tuple[float, float] | None:
        """Where the centre line crosses the horizontal plane at `z_m` (the topmost crossing)."""
        line = self.polyline()
        for a, b in itertools.pairwise(line):
            if (a[2] - z_m) * (b[2] - z_m) <= 0 and a[2] != b[2]:
                t = (a[2] - z_m) / (a[2] - b[2])
                p = a + t * (b - a)
                return float(p[0]), float(p[1])
        return None


def hanging_bend(
    rest: np.ndarray, k: float, segment_m: float, segment_weight_n: float, iterations: int = 30
) -> tuple[np.ndarray, bool]:
    """The joints' turns away from their rest (rad) of a chain of equal links hanging in a
    vertical plane, each joint a torsion spring of stiffness `k` (N m/rad) with its rest turn
    `rest[i]`, joint 0 at the fixture, every link of weight `segment_weight_n` with its centre
    of mass mid-link: the minimum of the springs' and gravity's energy nearest the rest shape
    (Newton's method from it, each step halved until the energy falls), and whether it
    converged.

    With phi_i the angle of link i from the vertical (the sum of the turns down to it), the
    energy is k/2 sum (turn_i - rest_i)^2 - sum w_i cos(phi_i), where w_i is the weight below
    joint i times the lever of one link (the links below it and half of its own): its gradient
    in phi is tridiagonal, its Hessian too, and Newton converges in about five steps for the
    bends of real cables. This is the equilibrium PyBullet's chain holds (the springs' torques,
    Cable.apply_bending, are -k times the rotation vector, the gradient of the same energy): a
    test steps it 0.8 s from there and it moves less than a micrometre."""
    n = len(rest)
    w = segment_weight_n * segment_m * (n - np.arange(n) - 0.5)
    diagonal = np.full(n, 2.0 * k)
    diagonal[-1] = k  # the free end's link has no joint below it
    coupling = -k * (np.eye(n, k=1) + np.eye(n, k=-1))

    def energy(phi: np.ndarray) -> tuple[float, np.ndarray]:
        bend = np.diff(phi, prepend=0.0) - rest
        return 0.5 * k * float(bend @ bend) - float(w @ np.cos(phi)), bend

    def gradient(phi: np.ndarray, bend: np.ndarray) -> np.ndarray:
        return k * (bend - np.append(bend[1:], 0.0)) + w * np.sin(phi)

    phi = np.cumsum(rest)
    value, bend = energy(phi)
    for _ in range(iterations):
        slope = gradient(phi, bend)
        hessian = np.diag(diagonal + w * np.cos(phi)) + coupling
        # Where links stand above the horizontal the Hessian may not be positive definite:
        # shifted until it is, the step goes downhill.
        shift = 0.0
        while True:
            try:
                np.linalg.cholesky(hessian + shift * np.eye(n))
                break
            except np.linalg.LinAlgError:
                shift = max(2.0 * shift, 1e-3 * k)
        step = np.linalg.solve(hessian + shift * np.eye(n), -slope)
        share = 1.0
        while True:
            tried, tried_bend = energy(phi + share * step)
            if tried <= value or share < 1e-3:
                break
            share /= 2
        if tried > value:  # no step lowers the energy: as low as the rounding lets it go
            break
        phi, value, bend = phi + share * step, tried, tried_bend
        if float(np.abs(share * step).max()) < 1e-12:
            break
    solved = float(np.abs(gradient(phi, bend)).max()) < 1e-9 * max(k, float(w[0]))
    return bend, solved


# Consecutive steps at rest that end settling (the links slower than 1 mm/s on average).
STILL_STEPS = 5


def settle(client: BulletClient, cable: Cable, dt_s: float, from_rest: bool = False) -> int:
    """Let the cable come to rest; the physics steps it took. It is put at its static
    equilibrium first (Cable.hang_still), where it stays: STILL_STEPS steps with the links
    slower than 1 mm/s on average end it. Where that solve did not converge, or `from_rest`
    (the reference: the cable let go from its rest shape), it is stepped up to `settle_s` with
    kinetic damping (velocities zeroed at each peak of the kinetic energy), which converges
    without the drift out of its plane that heavy damping causes, for a third of that at least
    (let go from rest, it moves slower than 1 mm/s in its first steps and at each zeroing)."""
    previous = 0.0
    rising = False
    steps = round(cable.model.settle_s / dt_s)
    hanging = not from_rest and cable.hang_still()
    least = 0 if hanging else steps // 3
    still = 0
    for step in range(steps):
        cable.apply_bending()
        client.stepSimulation()
        energy = cable.kinetic_energy()
        still = still + 1 if energy < cable.rest_energy else 0
        if step >= least and still >= STILL_STEPS:
            return step + 1
        if energy < previous and rising:
            cable.stop()
            energy = 0.0
            rising = False
        else:
            rising = energy > previous
        previous = energy
    return steps
