"""KUKA frames: A, B, C as Z, Y', X'' angles in degrees; `*` as KRL's geometric operator."""

import pytest

from krlgen.model.frames import Frame, abc_from_matrix, matrix_from_abc

ANGLES = [
    (0, 0, 0),
    (30, 0, 0),
    (0, 45, 0),
    (0, 0, -60),
    (10, 20, 30),
    (-170, 80, 100),
    (179, -45, -179),
]


@pytest.mark.parametrize("abc", ANGLES)
def test_abc_round_trips_through_the_rotation_matrix(abc):
    again = matrix_from_abc(*abc_from_matrix(matrix_from_abc(*abc)))
    for row, row_again in zip(matrix_from_abc(*abc), again):
        assert row == pytest.approx(row_again, abs=1e-12)


def test_a_turns_about_z_first():
    # A = 90: the frame's X axis points along the parent's Y.
    r = matrix_from_abc(90, 0, 0)
    assert [r[0][0], r[1][0], r[2][0]] == pytest.approx([0, 1, 0], abs=1e-12)


def test_b_90_points_the_z_axis_along_the_parents_x():
    # The flange at HOME reads A 0, B 90, C 0: its Z axis (out of the flange) points forward.
    r = matrix_from_abc(0, 90, 0)
    assert [r[0][2], r[1][2], r[2][2]] == pytest.approx([1, 0, 0], abs=1e-12)


@pytest.mark.parametrize("abc", ANGLES)
def test_a_frame_times_its_inverse_is_the_null_frame(abc):
    f = Frame(100, -50, 300, *abc)
    null = f * f.inverse()
    assert [null.x, null.y, null.z] == pytest.approx([0, 0, 0], abs=1e-9)
    assert matrix_from_abc(null.a, null.b, null.c)[0] == pytest.approx((1, 0, 0), abs=1e-9)


def test_chained_frames_apply_the_inner_one_first():
    base = Frame(1000, 0, 0, 90, 0, 0)
    assert base.apply((100, 0, 0)) == pytest.approx((1000, 100, 0))
    assert (base * Frame(100, 0, 0)).position == pytest.approx((1000, 100, 0))


def test_abc_at_b_90_reads_a_and_c_from_the_matrix_not_from_rounding_noise():
    # The flange of a horizontal gripper as forward kinematics computes it: B = 90 deg with r20
    # one rounding step short of -1 and noise where cos B would be. The angles must still
    # describe the matrix (asin turned the noise into A 71.6 deg, C 45 deg here).
    r = ((1e-17, 0.0, 1.0), (3e-17, 1.0, 0.0), (-0.9999999999999998, 1e-17, 1e-17))
    again = matrix_from_abc(*abc_from_matrix(r))
    for row, row_again in zip(r, again):
        assert row == pytest.approx(row_again, abs=1e-6)
