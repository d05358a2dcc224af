"""The robot model the generator checks reach against (KR 16-2 geometry standing in for the KR 15)."""

import pytest

from krlgen.model.frames import Frame
from krlgen.model.robot import KR15, reach_problem, wrist_point


def test_home_is_reachable_with_a2_minus_90_and_a3_90():
    # The wrist point at HOME {0,-90,90,0,0,0} lies 158 mm behind the flange at X 1088, Z 1320.
    assert reach_problem(KR15, (1088 - 158, 0, 1320)) is None


def test_wrist_point_is_behind_the_flange_along_its_z_axis():
    flange_home = Frame(1088, 0, 1320, 0, 90, 0)
    wrist = wrist_point(KR15, Frame(), Frame(), flange_home)
    assert wrist == pytest.approx((930, 0, 1320))


def test_tool_and_base_move_the_wrist_point():
    base = Frame(500, 0, 0)
    tool = Frame(0, 0, 200)
    wrist = wrist_point(KR15, base, tool, Frame(588 + 200, 0, 1320, 0, 90, 0))
    assert wrist == pytest.approx((930, 0, 1320))


def test_too_far_is_unreachable():
    assert "the arm reaches 1351 mm" in reach_problem(KR15, (2000, 0, 800))


def test_too_close_to_the_shoulder_breaks_the_a3_limit():
    assert "A3 would have to stand at" in reach_problem(KR15, (300, 0, 700))
