"""Kinematics of the controller model: forward and inverse, Status and Turn, limits, errors.

The joint chain is the ROS-Industrial KR 16-2 description (the KR 15 stand-in,
docs/sources.md, "The robot"), with the numbers taken from a `krlgen.model.robot.RobotModel`:
joint value = KUKA axis angle; A1 turns about -Z at the A2 height, A2 and A3 about +Y, A4 about
-X, A5 about +Y, A6 about -X; A2 sits `shoulder_offset_mm` in front of A1, A3 `upper_arm_mm`
along the upper arm, the wrist point `forearm_mm` along the forearm and `forearm_offset_mm`
below it; the flange is `wrist_to_flange_mm` beyond the wrist point. KUKA's FLANGE frame is the
URDF's last link turned +90 deg about Y (ROS-I `tool0`): its Z axis points out of the flange.
$WORLD is the robot foot ($ROBROOT); $BASE is given in $WORLD, $TOOL in FLANGE, and a
Cartesian position is the TCP in $BASE, as in KRL.

Status and Turn (no public source settles every bit; what is chosen here, and why):

- S bit 0 = 1: the wrist point lies in the overhead area, i.e. its X in the A1 coordinate system
  (the foot frame turned with A1) is negative. This is the KUKA manual's definition as quoted on
  robot-forum.com (thread 7173); a wrist point exactly on the A1 axis counts as basic area.
- S bit 1 = 1: A3 >= phi, elbow up, where phi = -atan(forearm_offset / forearm) (-2.99 deg on
  the KR 16-2) is the A3 angle at which the wrist point crosses the line through A2 and A3. The
  manual says the switching angle "depends on the offset" without giving it; this line is the
  only place the two elbow solutions meet, so it is the natural choice, but it is a choice.
  Bit 1 = 1 for the usual pose is what KUKA's everyday S 2 / S 6 teach points imply (A3 > 0).
- S bit 2 = 1: A5 < 0. Common taught points pair S 6 with T bit 4 set (A5 < 0), and KUKA|prc's
  inverse kinematics gives A5 <= 0 for bit 2 = 1. A robot-forum.com thread (45777) reports that
  some manuals word bit 2 as the flange pointing up or down relative to A4's zero and are
  ambiguous, and that the A5 sign matters in practice. Unsure, to check on a controller. A5 = 0
  exactly (singular anyway) counts as positive here, so S bit 2 always equals T bit 4.
- T bit k = 1 iff axis A(k+1) < 0 (0 counts as positive). T picks the one angle of each axis with
  that sign, v or v -+ 360 deg; when that angle is outside the software limits the target fails
  with the limit switch error, as on the controller. (A vendor note says KSS ignores T within
  +-2 deg of 0; not modelled.)

Without S, `solve` takes the configuration nearest to `near` (sum of squared axis differences),
which is what LIN and CIRC need: they keep the configuration they started in. Without T each
axis takes the turn nearest to `near`. Without `near`, HOME {0, -90, 90, 0, 0, 0} stands in.

Singularities: the controller cannot split a rotation between A4 and A6 when A5 is within
+-0.01812 deg of 0 (the band KUKA's manual gives for the alpha-5 position, quoted from memory),
nor choose A1 when the wrist point is within 1 mm of the A1 axis (our choice; no KUKA figure
found). Without `near` such a target raises; with `near` the exact solution is returned, and at
the exact singularity A4 (or A1) keeps `near`'s value, so a LIN can pass through. Large A4/A1
speeds near a singularity are for the motion model to notice, not for this module.

Everything is plain `math` on tuples: `solve` and `tcp_pose` run once per 12 ms tick during a
LIN, and on 3x3 matrices numpy's per-call overhead costs more than the arithmetic. Only
`flange_pose` hands out a numpy matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from krlgen.model.frames import Frame, Matrix, abc_from_matrix, matmul, matrix_from_abc
from krlgen.model.robot import MODELS, RobotModel
from verifier.controller.values import ControllerError

# $BASE and $TOOL stay the same for many ticks: their matrices are worth keeping.
_rotation = lru_cache(maxsize=256)(matrix_from_abc)

Axes = tuple[float, float, float, float, float, float]

HOME_AXES_DEG: Axes = (0.0, -90.0, 90.0, 0.0, 0.0, 0.0)
WRIST_SINGULARITY_DEG = 0.01812
OVERHEAD_SINGULARITY_MM = 1.0

# Below these the split is not merely ill-conditioned but numerically meaningless.
_EXACTLY_SINGULAR = 1e-12  # |sin A5|, and the wrist point's distance from A1 in mm
_REACH_TOLERANCE = 1e-9  # relative: a stretched arm is still reachable through round-off
_TURN_SNAP_DEG = 1e-9  # an angle this close to 0 is 0, so round-off cannot flip a Turn bit

_DEG = 180.0 / math.pi
_RAD = math.pi / 180.0


class KinematicsError(ControllerError):
    """A target the controller refuses: `message` is its text, `detail` says why in numbers."""

    def __init__(self, kind: str, message: str, detail: str, axis: int | None = None):
        super().__init__(f"{message} ({detail})")
        self.kind = kind  # "workspace", "software_limit" or "singularity"
        self.message = message
        self.detail = detail
        self.axis = axis


def _software_limit(axis: int, value: float, limits: tuple[float, float]) -> KinematicsError:
    sign = "-" if value < limits[0] else "+"
    limit = limits[0] if sign == "-" else limits[1]
    return KinematicsError(
        "software_limit",
        f"Software limit switch {sign}A{axis}",
        f"A{axis} would stand at {value:.3f} deg, the limit is {limit:g} deg",
        axis,
    )


def check_axis_limits(model: RobotModel, axes: Sequence[float]) -> None:
    """Raise the software limit switch error of the first axis outside its limits."""
    for i, (value, limits) in enumerate(zip(axes, model.axis_limits_deg, strict=True)):
        if not limits[0] <= value <= limits[1]:
            raise _software_limit(i + 1, value, limits)


# --- forward kinematics ------------------------------------------------------------------------


def _forward(model: RobotModel, axes: Sequence[float]) -> tuple[Matrix, tuple[float, float, float]]:
    """The FLANGE frame in $WORLD as (rotation, position)."""
    # numpy's scalars (the cell interpolates its axes as arrays) take twice as long as floats
    # through this arithmetic, for the same results.
    q1, q2, q3, q4, q5, q6 = axes.tolist() if isinstance(axes, np.ndarray) else axes
    q1 *= _RAD
    q2 *= _RAD
    q23 = q2 + q3 * _RAD
    c1, s1 = math.cos(q1), math.sin(q1)
    c2, s2 = math.cos(q2), math.sin(q2)
    c23, s23 = math.cos(q23), math.sin(q23)
    # The wrist point in the arm plane (A1 coordinate system: X along the arm, Z up).
    upper, fore, off = model.upper_arm_mm, model.forearm_mm, model.forearm_offset_mm
    x = model.shoulder_offset_mm + upper * c2 + fore * c23 - off * s23
    z = model.shoulder_height_mm - upper * s2 - fore * s23 - off * c23
    # R03 = Rz(-A1) Ry(A2 + A3); W = Rx(-A4) Ry(A5) Rx(-A6).
    r00, r01, r02 = c1 * c23, s1, c1 * s23
    r10, r11, r12 = -s1 * c23, c1, -s1 * s23
    r20, r22 = -s23, c23
    ca, sa = math.cos(q4 * _RAD), -math.sin(q4 * _RAD)
    cb, sb = math.cos(q5 * _RAD), math.sin(q5 * _RAD)
    cc, sc = math.cos(q6 * _RAD), -math.sin(q6 * _RAD)
    w00, w01, w02 = cb, sb * sc, sb * cc
    w10, w11, w12 = sa * sb, ca * cc - sa * cb * sc, -ca * sc - sa * cb * cc
    w20, w21, w22 = -ca * sb, sa * cc + ca * cb * sc, -sa * sc + ca * cb * cc
    # L = R03 W is the last link; FLANGE = L Ry(90): its columns are (-L2, L1, L0).
    l00 = r00 * w00 + r01 * w10 + r02 * w20
    l10 = r10 * w00 + r11 * w10 + r12 * w20
    l20 = r20 * w00 + r22 * w20
    l01 = r00 * w01 + r01 * w11 + r02 * w21
    l11 = r10 * w01 + r11 * w11 + r12 * w21
    l21 = r20 * w01 + r22 * w21
    l02 = r00 * w02 + r01 * w12 + r02 * w22
    l12 = r10 * w02 + r11 * w12 + r12 * w22
    l22 = r20 * w02 + r22 * w22
    d = model.wrist_to_flange_mm
    rotation = ((-l02, l01, l00), (-l12, l11, l10), (-l22, l21, l20))
    return rotation, (c1 * x + d * l00, -s1 * x + d * l10, z + d * l20)


def flange_pose(model: RobotModel, axes_deg: Sequence[float]) -> np.ndarray:
    """The FLANGE frame in $WORLD (= robot foot) as a 4x4 homogeneous matrix, mm."""
    r, p = _forward(model, axes_deg)
    return np.array(
        [
            [r[0][0], r[0][1], r[0][2], p[0]],
            [r[1][0], r[1][1], r[1][2], p[1]],
            [r[2][0], r[2][1], r[2][2], p[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_joint_origins(model: RobotModel) -> tuple[tuple[float, float, float], ...]:
    """Where each of A1..A6 sits in its parent's frame at zero axes (mm), then the flange in A6's:
    the same chain as `flange_pose` (A4 starts on the forearm's axis below A3, A5 and A6 turn
    about the wrist point)."""
    return (
        (0.0, 0.0, model.shoulder_height_mm),
        (model.shoulder_offset_mm, 0.0, 0.0),
        (model.upper_arm_mm, 0.0, 0.0),
        (0.0, 0.0, -model.forearm_offset_mm),
        (model.forearm_mm, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (model.wrist_to_flange_mm, 0.0, 0.0),
    )


# The joints' axes in their own frames (ROS-I KR 16-2: A1, A4 and A6 turn about negative axes).
LINK_JOINT_AXES = ((0, 0, -1), (0, 1, 0), (0, 1, 0), (-1, 0, 0), (0, 1, 0), (-1, 0, 0))


def link_frames(model: RobotModel, axes_deg: Sequence[float]) -> list[np.ndarray]:
    """The frames of the links A1..A6 and of FLANGE in $WORLD (= robot foot) at `axes_deg`, seven
    4x4 matrices in mm; each link's frame sits on its joint and turns with it, the last one equals
    `flange_pose`."""
    frames = []
    m = np.eye(4)
    origins = link_joint_origins(model)
    for origin, axis, q in zip(origins, LINK_JOINT_AXES, axes_deg, strict=False):
        step = np.eye(4)
        step[:3, :3] = _axis_rotation(axis, math.radians(q))
        step[:3, 3] = origin
        m = m @ step
        frames.append(m)
    flange = np.eye(4)
    flange[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # Ry(+90 deg)
    flange[:3, 3] = origins[-1]
    frames.append(m @ flange)
    return frames


def _axis_rotation(axis: Sequence[float], angle: float) -> np.ndarray:
    """The rotation by `angle` (rad) about the unit `axis` (Rodrigues)."""
    k = np.array(axis, dtype=float)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * (cross @ cross)


def _mul_t(p: Matrix, q: Matrix) -> Matrix:
    """p transposed times q."""
    (a, d, g), (b, e, h), (c, f, i) = p
    (j, k, l_), (m, n, o), (r, s, t) = q
    return (
        (a * j + b * m + c * r, a * k + b * n + c * s, a * l_ + b * o + c * t),
        (d * j + e * m + f * r, d * k + e * n + f * s, d * l_ + e * o + f * t),
        (g * j + h * m + i * r, g * k + h * n + i * s, g * l_ + h * o + i * t),
    )


def tcp_pose(model: RobotModel, axes: Sequence[float], base: Frame, tool: Frame) -> Frame:
    """The TCP of `tool` in `base` at `axes` (degrees): what $POS_ACT reads."""
    rf, pf = _forward(model, axes)
    rt = _rotation(tool.a, tool.b, tool.c)
    rb = _rotation(base.a, base.b, base.c)
    tx, ty, tz = tool.x, tool.y, tool.z
    # TCP in WORLD, then into BASE: p = Rb^T (pw - pb), R = Rb^T Rf Rt.
    px = pf[0] + rf[0][0] * tx + rf[0][1] * ty + rf[0][2] * tz - base.x
    py = pf[1] + rf[1][0] * tx + rf[1][1] * ty + rf[1][2] * tz - base.y
    pz = pf[2] + rf[2][0] * tx + rf[2][1] * ty + rf[2][2] * tz - base.z
    r = _mul_t(rb, matmul(rf, rt))
    a, b, c = abc_from_matrix(r)
    return Frame(
        rb[0][0] * px + rb[1][0] * py + rb[2][0] * pz,
        rb[0][1] * px + rb[1][1] * py + rb[2][1] * pz,
        rb[0][2] * px + rb[1][2] * py + rb[2][2] * pz,
        a,
        b,
        c,
    )


def _elbow_phi_deg(model: RobotModel) -> float:
    """The A3 angle at which the wrist point crosses the line through A2 and A3 (S bit 1)."""
    return -math.degrees(math.atan2(model.forearm_offset_mm, model.forearm_mm))


def status_turn(model: RobotModel, axes: Sequence[float]) -> tuple[int, int]:
    """KUKA's Status and Turn of an axis position (bit conventions: module docstring)."""
    q2, q3 = axes[1] * _RAD, (axes[1] + axes[2]) * _RAD
    x = (
        model.shoulder_offset_mm
        + model.upper_arm_mm * math.cos(q2)
        + model.forearm_mm * math.cos(q3)
        - model.forearm_offset_mm * math.sin(q3)
    )
    status = (
        (1 if x < 0.0 else 0)
        | (2 if axes[2] >= _elbow_phi_deg(model) else 0)
        | (4 if axes[4] < 0.0 else 0)
    )
    turn = sum(1 << k for k, value in enumerate(axes) if value < 0.0)
    return status, turn


# --- inverse kinematics ------------------------------------------------------------------------


def _wrap(deg: float) -> float:
    """The angle in (-180, 180]."""
    deg = math.fmod(deg, 360.0)
    if deg > 180.0:
        return deg - 360.0
    if deg <= -180.0:
        return deg + 360.0
    return deg


def _apart(a: float, b: float) -> float:
    """How far apart two angles are on the circle, 0..180 deg."""
    return abs(_wrap(a - b))


def _with_turn(deg: float, negative: bool) -> float:
    """The one angle v or v -+ 360 with the sign Turn asks for (`deg` in (-360, 360))."""
    if -_TURN_SNAP_DEG < deg < _TURN_SNAP_DEG:
        deg = 0.0
    if negative:
        return deg if deg < 0.0 else deg - 360.0
    return deg if deg >= 0.0 else deg + 360.0


def _nearest_turn(deg: float, ref: float, limits: tuple[float, float]) -> float:
    """Of v + k * 360, the one within limits nearest `ref` (or nearest `ref` if none is)."""
    best = deg if -180.0 <= ref - deg <= 180.0 else deg + 360.0 * round((ref - deg) / 360.0)
    low, high = limits
    if low <= best <= high:
        return best
    for other in (best - 360.0, best + 360.0) if ref < best else (best + 360.0, best - 360.0):
        if low <= other <= high:
            return other
    return best


def _turned(
    raw: Axes, turn: int | None, ref: Sequence[float], limits: tuple[tuple[float, float], ...]
) -> tuple[Axes, float, int]:
    """The axes with their turns, their squared distance from `ref`, the first axis off limits."""
    if turn is None:
        axes = (
            _nearest_turn(raw[0], ref[0], limits[0]),
            _nearest_turn(raw[1], ref[1], limits[1]),
            _nearest_turn(raw[2], ref[2], limits[2]),
            _nearest_turn(raw[3], ref[3], limits[3]),
            _nearest_turn(raw[4], ref[4], limits[4]),
            _nearest_turn(raw[5], ref[5], limits[5]),
        )
    else:
        axes = (
            _with_turn(raw[0], bool(turn & 1)),
            _with_turn(raw[1], bool(turn & 2)),
            _with_turn(raw[2], bool(turn & 4)),
            _with_turn(raw[3], bool(turn & 8)),
            _with_turn(raw[4], bool(turn & 16)),
            _with_turn(raw[5], bool(turn & 32)),
        )
    cost = 0.0
    off = -1
    for i in range(6):
        value = axes[i]
        cost += (value - ref[i]) ** 2
        if off < 0 and not limits[i][0] <= value <= limits[i][1]:
            off = i
    return axes, cost, off


def _flange_target(pose: Frame, base: Frame, tool: Frame) -> tuple[Matrix, tuple[float, ...]]:
    """The FLANGE frame in $WORLD that puts the TCP of `tool` at `pose` in `base`."""
    rb = _rotation(base.a, base.b, base.c)
    rt = _rotation(tool.a, tool.b, tool.c)
    rw = matmul(rb, _rotation(pose.a, pose.b, pose.c))  # the TCP's orientation in WORLD
    # FLANGE = BASE : pose : TOOL^-1, so R = Rw Rt^T and p = pb + Rb pose - R ptool.
    rf = matmul(rw, ((rt[0][0], rt[1][0], rt[2][0]), (rt[0][1], rt[1][1], rt[2][1]),
                   (rt[0][2], rt[1][2], rt[2][2])))  # fmt: skip
    px, py, pz = pose.x, pose.y, pose.z
    tx, ty, tz = tool.x, tool.y, tool.z
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = rb
    (f00, f01, f02), (f10, f11, f12), (f20, f21, f22) = rf
    return rf, (
        base.x + b00 * px + b01 * py + b02 * pz - (f00 * tx + f01 * ty + f02 * tz),
        base.y + b10 * px + b11 * py + b12 * pz - (f10 * tx + f11 * ty + f12 * tz),
        base.z + b20 * px + b21 * py + b22 * pz - (f20 * tx + f21 * ty + f22 * tz),
    )


def _main_axes(
    model: RobotModel, wx: float, wy: float, wz: float, overhead: bool, elbow_up: bool, a1: float
) -> tuple[float, float, float]:
    """A1..A3 (radians) that put the wrist point at (wx, wy, wz); `a1` where A1 is free."""
    r = math.hypot(wx, wy)
    q1 = math.atan2(-wy, wx) if r > _EXACTLY_SINGULAR else a1
    x = r
    if overhead:
        q1 += math.pi
        x = -r
    upper = model.upper_arm_mm
    fore = math.hypot(model.forearm_mm, model.forearm_offset_mm)
    dx, dz = x - model.shoulder_offset_mm, wz - model.shoulder_height_mm
    dist2 = dx * dx + dz * dz
    cos_k = (dist2 - upper * upper - fore * fore) / (2.0 * upper * fore)
    if not -1.0 <= cos_k <= 1.0:
        if abs(cos_k) > 1.0 + _REACH_TOLERANCE:
            dist = math.sqrt(dist2)
            area = "overhead" if overhead else "basic"
            if cos_k > 0.0:
                why = f"the arm reaches {upper + fore:.1f} mm"
            else:
                why = f"closer than the arm folds ({abs(upper - fore):.1f} mm)"
            raise KinematicsError(
                "workspace",
                "Target position cannot be reached",
                f"workspace exceeded: the wrist point is {dist:.1f} mm from axis A2 "
                f"in the {area} area, {why}",
            )
        cos_k = 1.0 if cos_k > 0.0 else -1.0
    # k = A3 + (the offset's angle): the forearm's bend against the upper arm, >= 0 elbow up.
    k = math.acos(cos_k) if elbow_up else -math.acos(cos_k)
    q3 = k - math.atan2(model.forearm_offset_mm, model.forearm_mm)
    q2 = -(math.atan2(dz, dx) + math.atan2(fore * math.sin(k), upper + fore * math.cos(k)))
    return q1, q2, q3


def _wrist_axes(rf: Matrix, q1: float, q23: float, a4: float) -> tuple[float, float, float]:
    """A4..A6 (radians, A5 >= 0) that give FLANGE rotation `rf`; `a4` where A4 is free."""
    c1, s1, c23, s23 = math.cos(q1), math.sin(q1), math.cos(q23), math.sin(q23)
    # M = R03^T L with L = (fz, fy, -fx) the last link: M = Rx(-A4) Ry(A5) Rx(-A6).
    fx0, fy0, fz0 = rf[0]
    fx1, fy1, fz1 = rf[1]
    fx2, fy2, fz2 = rf[2]
    u0, u1, u2 = c1 * c23, -s1 * c23, -s23
    m00 = u0 * fz0 + u1 * fz1 + u2 * fz2
    m10 = s1 * fz0 + c1 * fz1
    m20 = c1 * s23 * fz0 - s1 * s23 * fz1 + c23 * fz2
    sin_b = math.hypot(m10, m20)
    if sin_b > _EXACTLY_SINGULAR:
        m01 = u0 * fy0 + u1 * fy1 + u2 * fy2
        m02 = -(u0 * fx0 + u1 * fx1 + u2 * fx2)
        return (
            -math.atan2(m10, -m20),
            math.atan2(sin_b, m00),
            -math.atan2(m01, m02),
        )
    # A4 and A6 turn about one line: only their sum (or difference) is given.
    m11 = s1 * fy0 + c1 * fy1
    m21 = c1 * s23 * fy0 - s1 * s23 * fy1 + c23 * fy2
    turned = math.atan2(m21, m11)
    if m00 > 0.0:  # A5 = 0: M = Rx(-(A4 + A6))
        return a4, 0.0, -turned - a4
    return a4, math.pi, turned + a4  # A5 = 180: M = Rx(A6 - A4)


def _configuration(
    model: RobotModel,
    rf: Matrix,
    wrist: tuple[float, float, float],
    overhead: bool,
    elbow_up: bool,
    ref: Sequence[float],
) -> tuple[Axes, float]:
    """The axes (deg, in (-180, 180], A5 >= 0) of one arm configuration, and its elbow bend."""
    q1, q2, q3 = _main_axes(model, *wrist, overhead, elbow_up, ref[0] * _RAD)
    q4, q5, q6 = _wrist_axes(rf, q1, q2 + q3, ref[3] * _RAD)
    bend = q3 * _DEG - _elbow_phi_deg(model)
    # A3 lies within (-180 - phi, 180 - phi) and A4..A6 come from atan2, so need no wrapping.
    return (_wrap(q1 * _DEG), _wrap(q2 * _DEG), q3 * _DEG, q4 * _DEG, q5 * _DEG, q6 * _DEG), bend


def _flipped(raw: Axes) -> Axes:
    """The other wrist solution: A4 and A6 half a turn on, A5 mirrored."""
    return (raw[0], raw[1], raw[2], _wrap(raw[3] + 180.0), -raw[4], _wrap(raw[5] + 180.0))


def _wrist_singularity(axes: Axes) -> KinematicsError:
    return KinematicsError(
        "singularity",
        "Wrist axis singularity",
        f"A5 would stand at {axes[4]:.5f} deg, which leaves A4 and A6 open",
        5,
    )


def solve(
    model: RobotModel,
    pose_in_base: Frame,
    base: Frame,
    tool: Frame,
    status: int | None = None,
    turn: int | None = None,
    near: Sequence[float] | None = None,
) -> Axes:
    """The axis angles (degrees) that put the TCP of `tool` at `pose_in_base` in `base`.

    `status` and `turn` select the configuration as KUKA's S and T do; without them the
    configuration and turns nearest to `near` (HOME if None) are taken. Raises KinematicsError
    for unreachable targets, software limit switches and singular targets (module docstring).
    """
    rf, pf = _flange_target(pose_in_base, base, tool)
    d = model.wrist_to_flange_mm
    wrist = (pf[0] - d * rf[0][2], pf[1] - d * rf[1][2], pf[2] - d * rf[2][2])
    ref = HOME_AXES_DEG if near is None else near
    band = near is None  # without near, a target in a singular band has no defined solution
    if band and math.hypot(wrist[0], wrist[1]) < OVERHEAD_SINGULARITY_MM:
        raise KinematicsError(
            "singularity",
            "Overhead singularity",
            f"the wrist point is {math.hypot(wrist[0], wrist[1]):.3f} mm from axis A1, "
            "which leaves A1 open",
            1,
        )
    limits = model.axis_limits_deg
    if status is not None:
        raw, _ = _configuration(model, rf, wrist, bool(status & 1), bool(status & 2), ref)
        if status & 4:
            raw = _flipped(raw)
        if band and abs(raw[4]) < WRIST_SINGULARITY_DEG:
            raise _wrist_singularity(raw)
        axes, _, off = _turned(raw, turn, ref, limits)
        if off >= 0:
            raise _software_limit(off + 1, axes[off], limits[off])
        return axes
    return _nearest(model, rf, wrist, turn, ref, band)


def _nearest(
    model: RobotModel,
    rf: Matrix,
    wrist: tuple[float, float, float],
    turn: int | None,
    ref: Sequence[float],
    band: bool,
) -> Axes:
    """Of the (up to) eight configurations, the solution nearest `ref` inside the limits.

    `ref`'s own configuration goes first; the others are skipped when a lower bound of their
    distance from `ref` (they differ from a known solution by half a turn of A1, of A4 and A6,
    or by twice the elbow bend in A3) already exceeds the best distance: a LIN then costs one
    configuration per tick, not eight.
    """
    limits = model.axis_limits_deg
    own, _ = status_turn(model, ref)
    area, elbow, flip = bool(own & 1), bool(own & 2), bool(own & 4)
    r = math.hypot(wrist[0], wrist[1])
    a1 = math.degrees(math.atan2(-wrist[1], wrist[0])) if r > _EXACTLY_SINGULAR else ref[0]
    other_area = (180.0 - _apart(a1 + (180.0 if area else 0.0), ref[0])) ** 2
    best: Axes | None = None
    best_cost = math.inf
    error: KinematicsError | None = None
    error_cost = math.inf
    elbow_bound = 0.0
    for n, (overhead, elbow_up) in enumerate(
        ((area, elbow), (area, not elbow), (not area, elbow), (not area, not elbow))
    ):
        if best is not None and (elbow_bound if n == 1 else other_area) >= best_cost:
            continue
        try:
            raw, bend = _configuration(model, rf, wrist, overhead, elbow_up, ref)
        except KinematicsError as unreachable:
            if error is None:
                error = unreachable
            continue
        if n == 0:
            elbow_bound = max(0.0, _apart(2.0 * bend, 0.0) - _apart(raw[2], ref[2])) ** 2
        if flip:
            raw = _flipped(raw)
        flip_bound = (180.0 - _apart(raw[3], ref[3])) ** 2 + (180.0 - _apart(raw[5], ref[5])) ** 2
        for other in (False, True):
            if other:
                if best is not None and flip_bound >= best_cost:
                    break
                raw = _flipped(raw)
            axes, cost, off = _turned(raw, turn, ref, limits)
            if band and abs(axes[4]) < WRIST_SINGULARITY_DEG:
                problem: KinematicsError | None = _wrist_singularity(axes)
            elif off >= 0:
                problem = _software_limit(off + 1, axes[off], limits[off])
            else:
                problem = None
            if problem is None:
                if cost < best_cost:
                    best, best_cost = axes, cost
            elif cost < error_cost:
                error, error_cost = problem, cost
    if best is not None:
        return best
    assert error is not None
    raise error


def start_axes(cell) -> tuple[float, ...]:
    """The axes of the cell's start pose, in KUKA's usual configuration (Status 2: basic area,
    elbow up, A5 positive) when it has one, else the one nearest to HOME."""
    model = MODELS[cell.robot.model]
    pose, base, tool = cell.skill.start.frame, cell.robot.base.frame, cell.robot.tool.frame
    try:
        return tuple(solve(model, pose, base, tool, status=2))
    except KinematicsError:
        return tuple(solve(model, pose, base, tool))
