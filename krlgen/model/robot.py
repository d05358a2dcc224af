"""Robot data the generator checks a cell against: geometry, axis limits, path speed.

The KR 15 has no public data sheet in our sources; its KR C1-era sibling geometry (the ROS-Industrial
KR 16-2 description, the same low-payload family) stands in for it (docs/sources.md, "The robot").
Real KR 15/2 numbers replace the table below without touching the code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from krlgen.model.frames import Frame, rotate


@dataclass(frozen=True)
class RobotModel:
    """Main-axis geometry (mm), axis limits (degrees), axis speeds and the fastest path velocity.

    The axis limits are the software limit switches ($SOFTN_END/$SOFTP_END) the controller
    checks; the geometry is the joint chain `verifier.controller.kinematics` computes with.
    """

    name: str
    shoulder_height_mm: float  # A2 axis above the robot foot
    shoulder_offset_mm: float  # A2 axis from the A1 axis, horizontally
    upper_arm_mm: float  # A2 to A3
    forearm_offset_mm: float  # forearm axis below the A2-A3 line
    forearm_mm: float  # A3 to the wrist point
    wrist_to_flange_mm: float
    a2_limits_deg: tuple[float, float]
    a3_limits_deg: tuple[float, float]
    v_path_max: float  # m/s; the KSS default and limit of $VEL.CP
    a1_limits_deg: tuple[float, float]
    a4_limits_deg: tuple[float, float]
    a5_limits_deg: tuple[float, float]
    a6_limits_deg: tuple[float, float]
    axis_speeds_deg_s: tuple[float, float, float, float, float, float]  # A1..A6, 100 % $VEL_AXIS

    @cached_property
    def axis_limits_deg(self) -> tuple[tuple[float, float], ...]:
        """The (negative, positive) software limit switches of A1..A6, in degrees."""
        return (
            self.a1_limits_deg,
            self.a2_limits_deg,
            self.a3_limits_deg,
            self.a4_limits_deg,
            self.a5_limits_deg,
            self.a6_limits_deg,
        )


# Geometry and limits: ROS-I kuka_kr16_support kr16_2_macro.xacro (KR 16-2 as the KR 15 stand-in).
# Axis speeds: the same file's joint velocity limits (from KUKA's "Spez KR 16" data sheet).
# Path velocity: 2.0 m/s is KSS's DEF_VEL_CP, the path velocity the controller plans with at most.
KR15 = RobotModel(
    name="KR 15",
    shoulder_height_mm=675.0,
    shoulder_offset_mm=260.0,
    upper_arm_mm=680.0,
    forearm_offset_mm=35.0,
    forearm_mm=670.0,
    wrist_to_flange_mm=158.0,
    a2_limits_deg=(-155.0, 35.0),
    a3_limits_deg=(-130.0, 154.0),
    v_path_max=2.0,
    a1_limits_deg=(-185.0, 185.0),
    a4_limits_deg=(-350.0, 350.0),
    a5_limits_deg=(-130.0, 130.0),
    a6_limits_deg=(-350.0, 350.0),
    axis_speeds_deg_s=(156.0, 156.0, 156.0, 330.0, 330.0, 615.0),
)

MODELS = {"KR 15": KR15}


def wrist_point(
    model: RobotModel, base: Frame, tool: Frame, pose: Frame
) -> tuple[float, float, float]:
    """The wrist point (mm, robot foot frame) when the TCP `tool` stands at `pose` in `base`.

    $WORLD is taken to be the robot foot ($ROBROOT), as on a floor-mounted robot.
    """
    flange = base * pose * tool.inverse()
    # The flange's Z axis points out of the flange (KUKA's FLANGE is ROS-I's `tool0`).
    z_axis = rotate(flange.rotation, (0.0, 0.0, 1.0))
    d = model.wrist_to_flange_mm
    return (flange.x - d * z_axis[0], flange.y - d * z_axis[1], flange.z - d * z_axis[2])


def reach_problem(model: RobotModel, wrist: tuple[float, float, float]) -> str | None:
    """Why the main axes cannot put the wrist point at `wrist`, or None when they can.

    Solves A2/A3 for the usual configuration (wrist in front of A1, elbow up) and checks the axis
    limits. The wrist axes A4..A6 are not checked here; the controller model does that.
    """
    rho = math.hypot(wrist[0], wrist[1]) - model.shoulder_offset_mm
    height = wrist[2] - model.shoulder_height_mm
    dist = math.hypot(rho, height)
    forearm = math.hypot(model.forearm_mm, model.forearm_offset_mm)
    longest = model.upper_arm_mm + forearm
    shortest = abs(model.upper_arm_mm - forearm)
    if dist > longest:
        return f"the wrist point is {dist:.0f} mm from axis A2, the arm reaches {longest:.0f} mm"
    if dist < shortest:
        return f"the wrist point is {dist:.0f} mm from axis A2, closer than the arm folds ({shortest:.0f} mm)"
    # Law of cosines; KUKA A2 is negative upwards, A3 positive lowers the forearm.
    cos_elbow = (model.upper_arm_mm**2 + forearm**2 - dist**2) / (2 * model.upper_arm_mm * forearm)
    elbow = math.degrees(math.acos(max(-1.0, min(1.0, cos_elbow))))
    cos_shoulder = (model.upper_arm_mm**2 + dist**2 - forearm**2) / (2 * model.upper_arm_mm * dist)
    shoulder = math.degrees(math.acos(max(-1.0, min(1.0, cos_shoulder))))
    elevation = math.degrees(math.atan2(height, rho))
    a2 = -(elevation + shoulder)
    a3 = 180.0 - elbow - math.degrees(math.atan2(model.forearm_offset_mm, model.forearm_mm))
    for axis, value, (low, high) in (
        ("A2", a2, model.a2_limits_deg),
        ("A3", a3, model.a3_limits_deg),
    ):
        if not low <= value <= high:
            return (
                f"{axis} would have to stand at {value:.0f} deg, outside {low:.0f}..{high:.0f} deg"
            )
    return None
