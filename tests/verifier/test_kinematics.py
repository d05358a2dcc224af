"""The controller model's kinematics: KR 16-2 joint chain, Status and Turn, limits, singularities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from krlgen.model.frames import Frame, matrix_from_abc
from krlgen.model.robot import KR15, reach_problem, wrist_point
from verifier.controller.kinematics import (
    HOME_AXES_DEG,
    KinematicsError,
    check_axis_limits,
    flange_pose,
    solve,
    status_turn,
    tcp_pose,
)

NULL = Frame()
ANGLE_TOL_RAD = math.radians(1e-6)


def assert_same_pose(actual: Frame, expected: Frame) -> None:
    """Positions within 1e-6 mm, orientations within 1e-6 deg (compared as matrices)."""
    assert actual.position == pytest.approx(expected.position, abs=1e-6)
    r, s = np.array(actual.rotation), np.array(expected.rotation)
    assert np.abs(r - s).max() < ANGLE_TOL_RAD


def random_axes(rng: np.random.Generator, count: int) -> list[tuple[float, ...]]:
    """Axis positions inside the limits, away from the singular and the stretched poses."""
    low = np.array([lim[0] for lim in KR15.axis_limits_deg])
    high = np.array([lim[1] for lim in KR15.axis_limits_deg])
    phi = -math.degrees(math.atan2(KR15.forearm_offset_mm, KR15.forearm_mm))
    found = []
    while len(found) < count:
        axes = tuple(float(v) for v in rng.uniform(low, high))
        wrist = flange_wrist(axes)
        if abs(axes[4]) < 1.0 or abs(axes[2] - phi) < 0.5 or math.hypot(*wrist[:2]) < 20.0:
            continue
        found.append(axes)
    return found


def flange_wrist(axes) -> tuple[float, float, float]:
    m = flange_pose(KR15, axes)
    return tuple(m[:3, 3] - KR15.wrist_to_flange_mm * m[:3, 2])


RANDOM_AXES = random_axes(np.random.default_rng(20240611), 4000)
BY_STATUS = {s: [q for q in RANDOM_AXES if status_turn(KR15, q)[0] == s] for s in range(8)}


# --- forward kinematics: the KR 16-2's flange at HOME and pointing down -------------------------


def test_flange_at_home_reads_x1088_z1320_b90():
    pose = tcp_pose(KR15, HOME_AXES_DEG, NULL, NULL)
    assert (pose.x, pose.y, pose.z, pose.a, pose.b, pose.c) == pytest.approx(
        (1088, 0, 1320, 0, 90, 0), abs=1e-9
    )


def test_flange_with_a5_at_90_points_down_and_reads_a180_b0_c180():
    pose = tcp_pose(KR15, (0, -90, 90, 0, 90, 0), NULL, NULL)
    assert (pose.x, pose.y, pose.z, pose.b) == pytest.approx((930, 0, 1162, 0), abs=1e-9)
    assert abs(pose.a) == pytest.approx(180, abs=1e-9)
    assert abs(pose.c) == pytest.approx(180, abs=1e-9)


def test_flange_pose_matrix_matches_the_tcp_pose_with_null_frames():
    axes = (12, -70, 80, 33, -45, 120)
    m = flange_pose(KR15, axes)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    assert m[:3, 3] == pytest.approx(pose.position, abs=1e-9)
    assert m[:3, :3] == pytest.approx(np.array(pose.rotation), abs=1e-12)
    assert m[3] == pytest.approx([0, 0, 0, 1])


def test_positive_a1_turns_the_arm_clockwise_towards_negative_y():
    pose = tcp_pose(KR15, (30, -90, 90, 0, 0, 0), NULL, NULL)
    assert pose.y == pytest.approx(-1088 * math.sin(math.radians(30)))
    assert pose.a == pytest.approx(-30)


def test_negative_a2_raises_the_upper_arm():
    level = tcp_pose(KR15, (0, 0, 90, 0, 0, 0), NULL, NULL)
    raised = tcp_pose(KR15, (0, -30, 90, 0, 0, 0), NULL, NULL)
    assert raised.z > level.z


def test_positive_a3_lowers_the_forearm():
    assert tcp_pose(KR15, (0, -90, 100, 0, 0, 0), NULL, NULL).z < 1320


def test_zero_pose_stretches_the_arm_forward_with_the_flange_facing_x():
    m = flange_pose(KR15, (0, 0, 0, 0, 0, 0))
    assert m[:3, 3] == pytest.approx((260 + 680 + 670 + 158, 0, 675 - 35))
    assert m[:3, 2] == pytest.approx((1, 0, 0))


# --- status and turn ----------------------------------------------------------------------------


def test_home_has_status_2_and_turn_2():
    assert status_turn(KR15, HOME_AXES_DEG) == (2, 2)


def test_wrist_point_behind_the_a1_axis_sets_status_bit_0():
    # A2 -150 tilts the upper arm back over the robot's foot.
    assert status_turn(KR15, (0, -150, 60, 0, 45, 0)) == (3, 2)


def test_elbow_down_clears_status_bit_1():
    assert status_turn(KR15, (0, -10, -60, 0, 30, 0)) == (0, 6)


def test_negative_a5_sets_status_bit_2():
    assert status_turn(KR15, (0, -90, 90, 0, -30, 0)) == (6, 2 | 16)


def test_status_bit_1_switches_where_the_wrist_point_crosses_the_a2_a3_line():
    phi = -math.degrees(math.atan2(35, 670))
    assert status_turn(KR15, (0, -45, phi + 0.01, 0, 45, 0))[0] & 2
    assert not status_turn(KR15, (0, -45, phi - 0.01, 0, 45, 0))[0] & 2


def test_turn_has_one_bit_per_negative_axis():
    assert status_turn(KR15, (-30, -90, 90, -200, 30, 300))[1] == 0b001011


def test_every_status_is_reachable_inside_the_limits():
    assert all(len(BY_STATUS[s]) >= 50 for s in range(8)), {s: len(q) for s, q in BY_STATUS.items()}


# --- inverse kinematics: round trips ------------------------------------------------------------


@pytest.mark.parametrize("status", range(8))
def test_status_and_turn_give_back_the_axes(status):
    for axes in BY_STATUS[status]:
        pose = tcp_pose(KR15, axes, NULL, NULL)
        s, t = status_turn(KR15, axes)
        assert solve(KR15, pose, NULL, NULL, s, t) == pytest.approx(axes, abs=1e-6)


@pytest.mark.parametrize("status", range(8))
def test_solution_puts_the_tcp_on_the_target_through_base_and_tool(status):
    rng = np.random.default_rng(status)
    base = Frame(400, -250, 120, 30, 5, -10)
    tool = Frame(20, -10, 180, 0, -30, 15)
    for axes in BY_STATUS[status][:200]:
        target = tcp_pose(KR15, axes, base, tool)
        s, t = status_turn(KR15, axes)
        solution = solve(KR15, target, base, tool, s, t)
        assert status_turn(KR15, solution) == (s, t)
        assert_same_pose(tcp_pose(KR15, solution, base, tool), target)
        near = tuple(v + d for v, d in zip(axes, rng.uniform(-2, 2, 6), strict=True))
        assert_same_pose(tcp_pose(KR15, solve(KR15, target, base, tool, near=near), base, tool),
                         target)  # fmt: skip


def test_status_and_turn_of_the_flange_down_pose_give_a5_90():
    pose = Frame(930, 0, 1162, 180, 0, 180)
    assert solve(KR15, pose, NULL, NULL, 2, 2) == pytest.approx((0, -90, 90, 0, 90, 0), abs=1e-9)


def test_status_bit_2_picks_the_flipped_wrist():
    pose = Frame(930, 0, 1162, 180, 0, 180)
    assert solve(KR15, pose, NULL, NULL, 6, 2 | 16) == pytest.approx(
        (0, -90, 90, 180, -90, 180), abs=1e-9
    )


def test_turn_bit_5_picks_a6_below_zero():
    axes = (10, -80, 100, 20, 50, 40)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    s, t = status_turn(KR15, axes)
    assert solve(KR15, pose, NULL, NULL, s, t | 32)[5] == pytest.approx(40 - 360)


def test_turn_bit_that_leaves_the_limits_is_a_software_limit_switch():
    axes = (10, -80, 100, 20, 50, 40)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    s, t = status_turn(KR15, axes)
    with pytest.raises(KinematicsError) as caught:
        solve(KR15, pose, NULL, NULL, s, t | 1)  # A1 would be 10 - 360
    assert caught.value.message == "Software limit switch -A1"


def test_a1_beyond_180_is_reached_through_its_turn_bit():
    axes = (182, -80, 100, 20, 50, 40)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    assert solve(KR15, pose, NULL, NULL, *status_turn(KR15, axes))[0] == pytest.approx(182)


# --- inverse kinematics without status: nearest to `near` -------------------------------------


def test_without_status_the_solution_nearest_to_near_is_taken():
    for axes in RANDOM_AXES[:300]:
        pose = tcp_pose(KR15, axes, NULL, NULL)
        near = tuple(v + 0.5 for v in axes)
        assert solve(KR15, pose, NULL, NULL, near=near) == pytest.approx(axes, abs=1e-6)


def test_without_status_the_nearest_of_all_eight_configurations_is_taken():
    rng = np.random.default_rng(7)
    targets, nears = RANDOM_AXES[:300], random_axes(rng, 300)
    for axes, near in zip(targets, nears, strict=True):
        pose = tcp_pose(KR15, axes, NULL, NULL)
        costs = []
        for s in range(8):
            try:
                candidate = solve(KR15, pose, NULL, NULL, s, near=near)
            except KinematicsError:
                continue
            costs.append(sum((c - n) ** 2 for c, n in zip(candidate, near, strict=True)))
        chosen = solve(KR15, pose, NULL, NULL, near=near)
        assert sum((c - n) ** 2 for c, n in zip(chosen, near, strict=True)) == pytest.approx(
            min(costs)
        )


def test_near_decides_between_elbow_up_and_elbow_down():
    up = (0, -60, 70, 30, 40, 50)
    pose = tcp_pose(KR15, up, NULL, NULL)
    down = solve(KR15, pose, NULL, NULL, status=0)
    assert status_turn(KR15, down)[0] == 0
    assert solve(KR15, pose, NULL, NULL, near=down) == pytest.approx(down, abs=1e-9)
    assert solve(KR15, pose, NULL, NULL, near=up) == pytest.approx(up, abs=1e-9)


def test_near_decides_the_turn_of_a6():
    axes = (0, -60, 70, 30, 40, 300)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    assert solve(KR15, pose, NULL, NULL, near=(0, -60, 70, 30, 40, 290))[5] == pytest.approx(300)
    assert solve(KR15, pose, NULL, NULL, near=(0, -60, 70, 30, 40, -50))[5] == pytest.approx(-60)


def test_without_status_and_near_the_solution_nearest_home_is_taken():
    pose = Frame(930, 0, 1162, 180, 0, 180)
    assert solve(KR15, pose, NULL, NULL) == pytest.approx((0, -90, 90, 0, 90, 0), abs=1e-9)


def test_status_without_turn_takes_the_turns_nearest_to_near():
    axes = (0, -60, 70, 30, 40, 300)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    s, _ = status_turn(KR15, axes)
    assert solve(KR15, pose, NULL, NULL, s, near=(0, -60, 70, 30, 40, 250)) == pytest.approx(axes)


def test_a_lin_keeps_its_configuration_tick_by_tick():
    start = (25, -40, 10, 120, -60, 200)
    s0 = status_turn(KR15, start)
    begin = tcp_pose(KR15, start, NULL, NULL)
    axes = start
    for i in range(1, 101):  # 300 mm straight down at constant orientation
        target = Frame(begin.x, begin.y, begin.z - 3.0 * i, begin.a, begin.b, begin.c)
        axes = solve(KR15, target, NULL, NULL, near=axes)
        assert_same_pose(tcp_pose(KR15, axes, NULL, NULL), target)
        assert status_turn(KR15, axes) == s0


# --- controller errors --------------------------------------------------------------------------


def test_target_beyond_the_reach_cannot_be_reached():
    with pytest.raises(KinematicsError) as caught:
        solve(KR15, Frame(2500, 0, 800, 0, 90, 0), NULL, NULL, 2, 0)
    assert caught.value.kind == "workspace"
    assert caught.value.message == "Target position cannot be reached"
    assert "workspace exceeded" in str(caught.value)


def test_target_at_the_a2_axis_is_closer_than_the_arm_folds():
    # Flange pointing up 158 mm above the A2 axis: the wrist point sits on A2.
    with pytest.raises(KinematicsError, match="closer than the arm folds"):
        solve(KR15, Frame(260, 0, 675 + 158, 0, 0, 0), NULL, NULL, status=2)


def test_target_needing_a3_below_its_limit_is_software_limit_switch_minus_a3():
    pose = tcp_pose(KR15, (0, 0, -140, 0, 30, 0), NULL, NULL)
    with pytest.raises(KinematicsError) as caught:
        solve(KR15, pose, NULL, NULL, 0, 4)
    assert caught.value.message == "Software limit switch -A3"
    assert caught.value.kind == "software_limit"
    assert caught.value.axis == 3


def test_target_needing_a5_above_its_limit_is_software_limit_switch_plus_a5():
    pose = tcp_pose(KR15, (0, -90, 90, 0, 140, 0), NULL, NULL)
    with pytest.raises(KinematicsError, match=r"^Software limit switch \+A5 \(A5 would stand at"):
        solve(KR15, pose, NULL, NULL, 2, 2)


def test_without_status_a_target_outside_every_configuration_reports_the_nearest_limit():
    # 400 mm below the foot, 300 mm in front: no configuration is inside the limits, and the
    # one nearest HOME needs A2 beyond +35 deg.
    with pytest.raises(KinematicsError, match=r"^Software limit switch \+A2 "):
        solve(KR15, Frame(300, 0, -400, 0, 180, 0), NULL, NULL, near=HOME_AXES_DEG)


def test_axis_values_outside_the_limits_name_the_axis_and_side():
    with pytest.raises(KinematicsError, match=r"^Software limit switch -A2 "):
        check_axis_limits(KR15, (0, -160, 90, 0, 0, 0))
    check_axis_limits(KR15, (185, 35, 154, -350, 130, 350))


def test_a5_at_zero_without_near_is_a_wrist_singularity():
    with pytest.raises(KinematicsError) as caught:
        solve(KR15, Frame(1088, 0, 1320, 0, 90, 0), NULL, NULL, 2, 2)
    assert caught.value.message == "Wrist axis singularity"
    assert caught.value.kind == "singularity"


def test_a5_inside_kukas_band_without_near_is_a_wrist_singularity():
    pose = tcp_pose(KR15, (0, -90, 90, 10, 0.015, 20), NULL, NULL)
    with pytest.raises(KinematicsError, match="Wrist axis singularity"):
        solve(KR15, pose, NULL, NULL, 2, 2)


def test_a5_just_outside_kukas_band_is_solved():
    axes = (0, -90, 90, 10, 0.02, 20)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    assert solve(KR15, pose, NULL, NULL, 2, 2) == pytest.approx(axes, abs=1e-6)


def test_a5_inside_kukas_band_with_near_is_solved_exactly():
    axes = (0, -90, 90, 10, 0.015, 20)
    pose = tcp_pose(KR15, axes, NULL, NULL)
    solution = solve(KR15, pose, NULL, NULL, near=(0, -90, 90, 12, 0.02, 18))
    assert_same_pose(tcp_pose(KR15, solution, NULL, NULL), pose)


def test_wrist_singularity_with_near_keeps_a4_and_gives_a6_the_rest():
    target = tcp_pose(KR15, (0, -90, 90, 30, 0, 10), NULL, NULL)  # A4 + A6 = 40 deg
    solution = solve(KR15, target, NULL, NULL, near=(0, -90, 90, 5, 0, 0))
    assert solution == pytest.approx((0, -90, 90, 5, 0, 35), abs=1e-9)
    assert_same_pose(tcp_pose(KR15, solution, NULL, NULL), target)


def test_wrist_point_on_the_a1_axis_without_near_is_an_overhead_singularity():
    # Flange pointing up: the wrist point is 158 mm below it, on the A1 axis.
    with pytest.raises(KinematicsError) as caught:
        solve(KR15, Frame(0, 0, 1558, 0, 0, 0), NULL, NULL, 2, 2)
    assert caught.value.message == "Overhead singularity"
    assert caught.value.axis == 1


def test_overhead_singularity_with_near_keeps_a1():
    target = Frame(0, 0, 1558, 0, 0, 0)
    solution = solve(KR15, target, NULL, NULL, near=(25, -120, 60, 0, 60, 0))
    assert solution[0] == pytest.approx(25)
    assert_same_pose(tcp_pose(KR15, solution, NULL, NULL), target)


# --- base and tool ------------------------------------------------------------------------------


def test_tcp_pose_is_base_inverse_flange_tool_in_krl_frame_algebra():
    axes = (-35, -70, 110, 80, -40, 170)
    base = Frame(800, 300, -50, 90, 0, 10)
    tool = Frame(0, 50, 230, 10, -90, 0)
    flange = tcp_pose(KR15, axes, NULL, NULL)
    expected = base.inverse() * flange * tool
    assert_same_pose(tcp_pose(KR15, axes, base, tool), expected)


def test_solve_applies_base_and_tool_like_krl_frame_algebra():
    axes = (-35, -70, 110, 80, -40, 170)
    base = Frame(800, 300, -50, 90, 0, 10)
    tool = Frame(0, 50, 230, 10, -90, 0)
    flange = tcp_pose(KR15, axes, NULL, NULL)
    target = base.inverse() * flange * tool
    assert solve(KR15, target, base, tool, *status_turn(KR15, axes)) == pytest.approx(
        axes, abs=1e-6
    )


def test_a_tool_along_the_flange_z_axis_moves_the_tcp_out_of_the_flange():
    pose = tcp_pose(KR15, HOME_AXES_DEG, NULL, Frame(0, 0, 200))
    assert pose.position == pytest.approx((1288, 0, 1320))


def test_a_base_shifted_along_x_shifts_the_reading_back():
    pose = tcp_pose(KR15, HOME_AXES_DEG, Frame(500, 0, 0), NULL)
    assert pose.position == pytest.approx((588, 0, 1320))


# --- the generator's simple reach check agrees ----------------------------------------------


def test_reach_problem_agrees_with_the_elbow_up_solution_on_a_grid_of_wrist_points():
    # Flange pointing along the wrist point's radius, so A4..A6 stay in their limits.
    agreed = refused = 0
    for x in range(-300, 2001, 100):
        for z in range(-800, 2401, 100):
            for azimuth in (0.0, 40.0):
                a = math.radians(azimuth)
                wrist = (x * math.cos(a), -x * math.sin(a), float(z))
                direction = matrix_from_abc(-azimuth, 60.0, 0.0)
                flange = Frame(
                    wrist[0] + 158 * direction[0][2],
                    wrist[1] + 158 * direction[1][2],
                    wrist[2] + 158 * direction[2][2],
                    -azimuth,
                    60.0,
                    0.0,
                )
                assert wrist_point(KR15, NULL, NULL, flange) == pytest.approx(wrist)
                if math.hypot(wrist[0], wrist[1]) < 1.0:
                    continue
                try:  # basic area, elbow up: the configuration reach_problem assumes
                    axes = solve(KR15, flange, NULL, NULL, status=2)
                except KinematicsError as error:
                    if error.kind == "software_limit" and error.axis not in (2, 3):
                        continue  # the wrist axes, which reach_problem does not check
                    assert reach_problem(KR15, wrist) is not None, (wrist, str(error))
                    refused += 1
                else:
                    assert status_turn(KR15, axes)[0] == 2
                    assert reach_problem(KR15, wrist) is None, (wrist, axes)
                    agreed += 1
    assert agreed > 100 and refused > 100
