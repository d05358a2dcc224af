"""The advance run against the main run: motion queue, advance-run stops, BRAKE and RESUME."""

from __future__ import annotations

import pytest

from support.krl_runs import data, run_text

FLANGE_DOWN = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)  # flange X 930, Y 0, Z 1162, A 180, B 0, C 180
DAT = (
    "DEFDAT PROG\n  DECL INT N=0\n  DECL REAL T_SET=0.0\n  DECL REAL T_OUT=0.0\n"
    "  DECL BOOL FOUND=FALSE\n  DECL E6POS P_HIT\n  DECL E6POS P_STOP\n  DECL REAL T_END=0.0\n"
    "ENDDAT\n"
)
# A LIN of 300 mm along Y from the flange-down pose, at 0.2 m/s: about 1.5 s.
LIN_FAR = "LIN {X 930.0,Y 300.0,Z 1162.0,A 180.0,B 0.0,C 180.0}"
TIME = "  $TIMER_STOP[1]=TRUE\n  $TIMER[1]=0\n  $TIMER_STOP[1]=FALSE\n"


def run(tmp_path, src: str, inputs=(), until_s: float = 20.0):
    controller, result = run_text(
        tmp_path, src, DAT, inputs=inputs, until_s=until_s, axes=FLANGE_DOWN
    )
    return controller, result


def test_ptp_moves_the_axes_to_the_target(tmp_path):
    src = "DEF PROG()\n  PTP {A1 30.0}\nEND\n"
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert c.main_run.axes[0] == pytest.approx(30.0, abs=1e-6)
    assert c.main_run.axes[1:] == pytest.approx(FLANGE_DOWN[1:], abs=1e-6)


def test_lin_moves_the_tcp_and_pos_act_follows(tmp_path):
    src = f"DEF PROG()\n  $VEL.CP=0.2\n  {LIN_FAR}\n  P_STOP=$POS_ACT\nEND\n"
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert data(c, "P_STOP")["Y"] == pytest.approx(300.0, abs=0.01)
    assert 1.5 <= result.time_s <= 2.0


def test_assignment_after_a_lin_runs_before_the_lin_ends_but_an_output_waits(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $VEL.CP=0.2\n  {LIN_FAR}\n  T_SET=$TIMER[1]\n"
        "  $OUT[3]=TRUE\n  T_OUT=$TIMER[1]\nEND\n"
    )
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert data(c, "T_SET") < 50  # the advance run was there at once
    assert data(c, "T_OUT") > 1400  # the $OUT write waited for the robot (advance-run stop)


def test_continue_lets_the_next_line_run_ahead(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $VEL.CP=0.2\n  {LIN_FAR}\n  CONTINUE\n  $OUT[3]=TRUE\n"
        "  T_OUT=$TIMER[1]\nEND\n"
    )
    c, _ = run(tmp_path, src)
    assert data(c, "T_OUT") < 50


SEARCH = """DEF PROG()
  $VEL.CP=0.2
  INTERRUPT DECL 21 WHEN $IN[7]==TRUE DO FOUND_IT()
  INTERRUPT ON 21
  SEARCH_MOVE()
  INTERRUPT OFF 21
  T_END=$TIMER[1]
  P_STOP=$POS_ACT
END
DEF SEARCH_MOVE()
  $ADVANCE=0
  $TIMER_STOP[1]=TRUE
  $TIMER[1]=0
  $TIMER_STOP[1]=FALSE
  {lin}
  {wait}
END
DEF FOUND_IT()
  INTERRUPT OFF 21
  {brake}
  P_HIT=$POS_INT
  FOUND=TRUE
  {resume}
END
"""


def search(**parts) -> str:
    values = {"lin": LIN_FAR, "wait": "WAIT FOR TRUE", "brake": "BRAKE", "resume": "RESUME"}
    values.update(parts)
    return SEARCH.format(**values)


def test_search_pattern_stops_at_the_edge_and_resumes_in_the_declaring_routine(tmp_path):
    c, result = run(tmp_path, search(), inputs=[(0.6, 7, True)])
    assert result.status == "ok", result.error and result.error.text
    hit, stop = data(c, "P_HIT"), data(c, "P_STOP")
    assert data(c, "FOUND") is True
    assert 50 < hit["Y"] < 150  # about 0.2 m/s * (0.6 s - acceleration) when the edge came
    assert hit["Y"] < stop["Y"] < hit["Y"] + 30  # stopped on the path just after the edge
    assert stop["Y"] < 299  # the rest of the LIN was abandoned
    kinds = [e["kind"] for e in result.events]
    assert kinds.index("interrupt") < kinds.index("brake") < kinds.index("resume")


def test_interrupt_without_brake_lets_the_motion_finish(tmp_path):
    c, result = run(tmp_path, search(brake="", resume=""), inputs=[(0.6, 7, True)])
    assert result.status == "ok", result.error and result.error.text
    assert data(c, "FOUND") is True
    assert data(c, "P_STOP")["Y"] == pytest.approx(300.0, abs=0.01)


def test_handler_that_brakes_and_returns_lets_the_robot_go_on(tmp_path):
    c, result = run(tmp_path, search(resume=""), inputs=[(0.6, 7, True)])
    assert result.status == "ok", result.error and result.error.text
    assert data(c, "P_STOP")["Y"] == pytest.approx(300.0, abs=0.01)


def test_resume_is_refused_when_the_advance_run_is_back_at_the_declaring_level(tmp_path):
    # Without WAIT FOR TRUE the advance run leaves SEARCH_MOVE while the robot still moves and
    # waits in PROG (WAIT SEC 0) with the interrupt still on.
    src = search(wait="").replace("  SEARCH_MOVE()\n", "  SEARCH_MOVE()\n  WAIT SEC 0\n")
    _, result = run(tmp_path, src, inputs=[(0.6, 7, True)])
    assert result.status == "error"
    assert "Impermissible program structure for RESUME" in result.error.text


def test_brake_f_stops_sooner_than_brake(tmp_path):
    stops = []
    for brake in ("BRAKE", "BRAKE F"):
        folder = tmp_path / brake.replace(" ", "_")
        folder.mkdir()
        c, result = run(folder, search(brake=brake), inputs=[(0.9, 7, True)])
        assert result.status == "ok", result.error and result.error.text
        stops.append(data(c, "P_STOP")["Y"] - data(c, "P_HIT")["Y"])
    assert stops[1] < stops[0]


def test_unreachable_target_is_a_runtime_error_with_its_line(tmp_path):
    src = "DEF PROG()\n  LIN {X 3000.0,Y 0.0,Z 1162.0,A 180.0,B 0.0,C 180.0}\nEND\n"
    _, result = run(tmp_path, src)
    assert result.status == "error" and result.error.line == 2
    assert "cannot be reached" in result.error.text


def test_ptp_rel_adds_to_the_axes(tmp_path):
    c, result = run(tmp_path, "DEF PROG()\n  PTP_REL {A1 10.0, A6 -20.0}\nEND\n")
    assert result.status == "ok", result.error and result.error.text
    assert (c.main_run.axes[0], c.main_run.axes[5]) == pytest.approx((10.0, -20.0), abs=1e-6)


def test_lin_rel_moves_along_the_base(tmp_path):
    src = "DEF PROG()\n  $VEL.CP=0.5\n  LIN_REL {Y 50.0}\n  P_STOP=$POS_ACT\nEND\n"
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert (data(c, "P_STOP")["X"], data(c, "P_STOP")["Y"]) == pytest.approx(
        (930.0, 50.0), abs=0.01
    )


def test_slower_vel_axis_makes_a_ptp_take_longer(tmp_path):
    times = []
    for percent in (100, 25):
        folder = tmp_path / str(percent)
        folder.mkdir()
        src = f"DEF PROG()\n  $VEL_AXIS[1]={percent}\n  PTP {{A1 60.0}}\nEND\n"
        _, result = run(folder, src)
        times.append(result.time_s)
    assert times[1] > 2.0 * times[0]


def test_circ_passes_its_auxiliary_point(tmp_path):
    src = (
        "DEF PROG()\n  $VEL.CP=0.3\n"
        "  CIRC {X 1030.0,Y 100.0,Z 1162.0,A 180.0,B 0.0,C 180.0}, {X 1130.0,Y 0.0,Z 1162.0,A 180.0,B 0.0,C 180.0}\n"
        "  P_STOP=$POS_ACT\nEND\n"
    )
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert (data(c, "P_STOP")["X"], data(c, "P_STOP")["Y"]) == pytest.approx(
        (1130.0, 0.0), abs=0.05
    )


def test_c_dis_blends_two_lins_so_the_robot_does_not_stop_between_them(tmp_path):
    times = []
    for approx in ("", " C_DIS"):
        folder = tmp_path / (approx.strip() or "exact")
        folder.mkdir()
        src = (
            "DEF PROG()\n  $VEL.CP=0.3\n  $APO.CDIS=20.0\n"
            f"  LIN {{X 930.0,Y 150.0,Z 1162.0,A 180.0,B 0.0,C 180.0}}{approx}\n"
            "  LIN {X 1080.0,Y 150.0,Z 1162.0,A 180.0,B 0.0,C 180.0}\nEND\n"
        )
        _, result = run(folder, src)
        assert result.status == "ok", result.error and result.error.text
        times.append(result.time_s)
    assert times[1] < times[0] - 0.05


def test_advance_zero_plans_no_second_motion_ahead(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $ADVANCE=0\n  $VEL.CP=0.2\n  {LIN_FAR}\n"
        "  LIN {X 930.0,Y 0.0,Z 1162.0,A 180.0,B 0.0,C 180.0}\n  T_SET=$TIMER[1]\nEND\n"
    )
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    # T_SET runs only once the second LIN is planned, after the first one has ended.
    assert data(c, "T_SET") > 1400


def test_software_limit_switch_stops_the_program(tmp_path):
    _, result = run(tmp_path, "DEF PROG()\n  PTP {A3 170.0}\nEND\n")
    assert result.status == "error" and result.error.line == 2
    assert "Software limit switch +A3" in result.error.text


def test_trigger_at_the_start_of_the_next_motion_runs_after_its_delay(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $VEL.CP=0.2\n  TRIGGER WHEN DISTANCE=0 DELAY=300 DO T_SET=$TIMER[1]\n"
        f"  {LIN_FAR}\nEND\n"
    )
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert 290 <= data(c, "T_SET") <= 330


def test_trigger_before_the_end_of_a_motion_calls_its_subprogram(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $VEL.CP=0.2\n"
        "  TRIGGER WHEN DISTANCE=1 DELAY=-200 DO MARK() PRIO=25\n"
        f"  {LIN_FAR}\n  WAIT SEC 0\n  T_END=$TIMER[1]\nEND\nDEF MARK()\n  T_SET=$TIMER[1]\n  $OUT[4]=TRUE\nEND\n"
    )
    c, result = run(tmp_path, src)
    assert result.status == "ok", result.error and result.error.text
    assert data(c, "T_END") - 260 <= data(c, "T_SET") <= data(c, "T_END") - 150
    assert c.outputs[4] is True


def test_an_output_in_an_interrupt_program_is_set_at_once_while_the_robot_moves(tmp_path):
    src = (
        f"DEF PROG()\n{TIME}  $VEL.CP=0.2\n  INTERRUPT DECL 21 WHEN $IN[7] DO MARK()\n"
        f"  INTERRUPT ON 21\n  {LIN_FAR}\n  WAIT SEC 0\nEND\n"
        "DEF MARK()\n  $OUT[4]=TRUE\n  T_SET=$TIMER[1]\nEND\n"
    )
    c, result = run(tmp_path, src, inputs=[(0.5, 7, True)])
    assert result.status == "ok", result.error and result.error.text
    assert 500 <= data(c, "T_SET") <= 530
