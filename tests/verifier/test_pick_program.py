"""The generated pick program, run by the interpreter against the ideal cell (no physics).

The ideal cell's barriers are pure geometry (verifier.cell.ideal_cell); that is enough to drive every
branch of the skill's logic. The physical cell (PyBullet, the barriers' response) is the
verifier's.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from krlgen.generate.render import render_skill
from krlgen.model.cell import load_cell
from support import SAMPLES
from support.krl_runs import data
from verifier.cell.ideal_cell import IdealCell
from verifier.controller.kinematics import solve, tcp_pose
from verifier.controller.krc import Controller
from verifier.krl.program_tree import load_tree

CELL = load_cell(SAMPLES / "cell.yaml")


def GeometricCell(cable_xy, diameter: float = 13.0, b2_works: bool = True) -> IdealCell:
    return IdealCell(CELL, cable_xy, diameter_mm=diameter, b2_works=b2_works)


def run_skill(
    tmp_path: Path,
    sensor: GeometricCell,
    v_scan: float = 0.2,
    v_feed: float = 0.1,
    until_s: float = 60.0,
    **operation,
):
    """The skill on the ideal cell; `operation`: the Controller's mode, override, stops."""
    for rel, content in render_skill(CELL, "cell.yaml").items():
        (tmp_path / Path(rel).name).write_bytes(content)
    axes = solve(
        KR15(), CELL.skill.start.frame, CELL.robot.base.frame, CELL.robot.tool.frame, status=2
    )
    controller = Controller(load_tree([tmp_path]), axes=tuple(axes), **operation)
    controller.tick_hooks.append(sensor)
    args = (v_scan, v_feed)
    result = controller.run("PICK_DLO", args, until_s=until_s)
    if until_s >= 60.0:
        assert result.status == "ok", result.error and f"{result.error.line}: {result.error.text}"
    return controller, result


def KR15():
    from krlgen.model.robot import KR15 as model

    return model


FIXTURE = (CELL.gallows.fixture.x, CELL.gallows.fixture.y)


def test_the_skill_picks_the_cable_and_puts_it_in_the_prism(tmp_path):
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE))
    assert data(controller, "PICK_RESULT") == 1
    grip = data(controller, "P_GRIP")
    assert math.dist((grip["X"], grip["Y"]), FIXTURE) < 6.0
    assert controller.outputs[CELL.io.gripper_close_out] is True


def test_a_cable_off_the_expected_place_is_found_by_a_rescan(tmp_path):
    far = (FIXTURE[0] + 50.0, FIXTURE[1] - 40.0)  # beyond B1's range at the first scan
    controller, _ = run_skill(tmp_path, GeometricCell(far))
    assert data(controller, "PICK_RESULT") == 1
    assert data(controller, "PICK_SCANS") == 2
    grip = data(controller, "P_GRIP")
    assert math.dist((grip["X"], grip["Y"]), far) < 6.0


def test_no_cable_ends_with_nothing_found_back_at_the_start(tmp_path):
    controller, _ = run_skill(tmp_path, GeometricCell(None))
    assert data(controller, "PICK_RESULT") == 2
    assert data(controller, "PICK_SCANS") == 1 + CELL.skill.rescans
    start = CELL.skill.start
    pose = tcp_pose(
        controller.model, controller.main_run.axes, CELL.robot.base.frame, CELL.robot.tool.frame
    )
    assert (pose.x, pose.y) == pytest.approx((start.x, start.y), abs=0.01)
    assert controller.outputs[CELL.io.gripper_open_out] is True


def test_an_object_wider_than_delta_s_max_is_too_large(tmp_path):
    controller, result = run_skill(tmp_path, GeometricCell(FIXTURE, diameter=40.0))
    assert data(controller, "PICK_RESULT") == 3
    assert any(
        e["kind"] == "interrupt" and e["number"] == CELL.skill.interrupts.too_large
        for e in result.events
    )


def test_a_pulse_the_latch_cannot_judge_is_measured_again_slowly_and_a_cable_that_fits_is_taken(
    tmp_path,
):
    # The ideal cell's pulse is the cable plus its 2 mm spot: 14.5 mm for a 12.5 mm cable, below
    # DS_MAX (15 mm). At 0.6 m/s $POS_INT is latched in steps of 7.2 mm, so the scan measures
    # 14.4 or 21.6 mm: the second would have been refused before the check knew the latch.
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE, diameter=12.5), v_scan=0.6)
    assert data(controller, "PICK_RESULT") == 1
    confirmed = data(controller, "DS_CONFIRM")
    assert abs(confirmed - 14.5) <= 1000 * data(controller, "V_CONFIRM") * 0.012 + 1e-6


def test_a_pulse_the_latch_cannot_judge_is_refused_when_the_slow_pass_finds_it_too_wide(tmp_path):
    # 18 mm + 2 mm spot: the fast scan latches 14.4 or 21.6 mm, both within one step of DS_MAX;
    # the confirming pass measures 20 mm and refuses it.
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE, diameter=18.0), v_scan=0.6)
    assert data(controller, "PICK_RESULT") == 3
    assert data(controller, "DS_CONFIRM") > data(controller, "DS_MAX")


def test_a_pulse_well_inside_ds_max_needs_no_second_look(tmp_path):
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE, diameter=8.0), v_scan=0.2)
    assert data(controller, "PICK_RESULT") == 1
    assert data(controller, "DS_CONFIRM") == 0.0


def test_a_guard_that_runs_out_early_looks_again_and_refuses_by_the_travel(tmp_path):
    # In T1 the controller holds the TCP to 250 mm/s, which the program cannot know ($OV_PRO
    # stays 100): the guard's time, for 0.8 m/s, runs out before the travel reached
    # DS_MAX + DS_LATCH; it looks again for the rest, and then refuses the 60 mm cable.
    controller, result = run_skill(
        tmp_path, GeometricCell(FIXTURE, diameter=60.0), v_scan=0.8, mode="T1"
    )
    assert data(controller, "PICK_RESULT") == 3
    guards = [
        e
        for e in result.events
        if e["kind"] == "interrupt" and e["number"] == CELL.skill.interrupts.too_large
    ]
    assert len(guards) == 2


def test_at_0_percent_override_nothing_moves_and_the_guard_divides_by_nothing(tmp_path):
    controller, result = run_skill(tmp_path, GeometricCell(FIXTURE), until_s=2.0, override=0)
    assert result.status == "error" and "still running" in result.error.text
    assert data(controller, "V_GUARD") > 0.0  # the guard's speed, not a division by zero
    assert not any(e["kind"] == "motion_end" for e in result.events)


def test_b2_never_interrupted_fails_the_grasp_after_every_retry(tmp_path):
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE, b2_works=False))
    assert data(controller, "PICK_RESULT") == 4
    assert data(controller, "PICK_TRIES") == 1 + CELL.skill.retries


def test_the_callers_settings_are_restored(tmp_path):
    controller, _ = run_skill(tmp_path, GeometricCell(FIXTURE))
    assert controller.system.variables["$ADVANCE"].value == 3
    assert controller.system.variables["$VEL"].value["CP"] == pytest.approx(2.0)


def test_latency_compensation_moves_the_measured_middle_back_along_the_motion(tmp_path):
    from verifier.experiments.sweep import cell_with

    errors = {}
    for on in (False, True):
        # The ideal cell's edges arrive 2..14 ms late (filter and tick); a barrier answering in 1 ms
        # makes the program's nominal delay 1 + 7 ms, close to that.
        cell = cell_with(
            CELL,
            {
                "skill.latency_compensation": on,
                "barriers.b1.response_time": 0.001,
                "skill.v_scan": 0.6,
            },
        )
        folder = tmp_path / str(on)
        folder.mkdir()
        for rel, content in render_skill(cell, "cell.yaml").items():
            (folder / Path(rel).name).write_bytes(content)
        axes = solve(
            KR15(), cell.skill.start.frame, cell.robot.base.frame, cell.robot.tool.frame, status=2
        )
        controller = Controller(load_tree([folder]), axes=tuple(axes))
        controller.tick_hooks.append(IdealCell(cell))
        args = (0.6, 0.1)
        result = controller.run("PICK_DLO", args, until_s=60.0)
        assert result.status == "ok" and data(controller, "PICK_RESULT") == 1
        seen = data(controller, "P_SEEN")
        errors[on] = seen["Y"] + CELL.barriers.b1.offset.eta - FIXTURE[1]
    assert abs(errors[True]) < abs(errors[False]) - 2.0


def test_an_override_raised_mid_scan_cannot_make_the_too_large_guard_look_too_late(tmp_path):
    """Issue 29, item 3: the guard is timed at the programmed V. Started at 10 %, raised to
    100 % just after B1's first edge on a 60 mm object, the scan stops within DS_MAX, the
    latch, the guard's margin, one cycle and the braking at 100 % (30.6 mm); timed at the
    starting 10 %, it looked ten times too late and the scan ran on 74 mm."""
    from verifier.controller.kinematics import tcp_pose

    (tmp_path / "first").mkdir()
    (tmp_path / "raised").mkdir()
    sensor = GeometricCell(FIXTURE, diameter=60.0)
    _, result = run_skill(tmp_path / "first", sensor, v_scan=0.2, override=10)
    first_edge = next(
        e["t"]
        for e in result.events
        if e["kind"] == "interrupt" and e["number"] == CELL.skill.interrupts.b1_begin
    )
    trace = []

    def where(c) -> None:
        pose = tcp_pose(KR15(), c.main_run.axes, CELL.robot.base.frame, CELL.robot.tool.frame)
        trace.append((c.time_s, (pose.x, pose.y)))

    sensor = GeometricCell(FIXTURE, diameter=60.0)
    for rel, content in render_skill(CELL, "cell.yaml").items():
        (tmp_path / "raised" / Path(rel).name).write_bytes(content)
    axes = solve(
        KR15(), CELL.skill.start.frame, CELL.robot.base.frame, CELL.robot.tool.frame, status=2
    )
    raised = Controller(
        load_tree([tmp_path / "raised"]),
        axes=tuple(axes),
        override=10,
        override_changes=((first_edge + 0.05, 100),),
    )
    raised.tick_hooks += [sensor, where]
    ran = raised.run("PICK_DLO", (0.2, 0.1), until_s=120.0)
    assert ran.status == "ok", ran.error
    assert data(raised, "PICK_RESULT") == 3  # too large
    begin = data(raised, "P_BEGIN")
    eta = CELL.eta
    travel = max(
        (xy[0] - begin["X"]) * eta[0] + (xy[1] - begin["Y"]) * eta[1]
        for t, xy in trace
        if t >= first_edge
    )
    v = 0.2
    allowed = (
        data(raised, "DS_MAX")
        + 1000 * v * 0.012  # the latch: one cycle's travel
        + v * data(raised, "MARGIN_B1")  # the guard's margin (ms) at V
        + 1000 * v * 0.012  # the guard's own detection, one cycle
        + 1000 * v * v / (2 * 2 * CELL.skill.acc_path)  # BRAKE F at twice the path's acceleration
    )
    assert 0 < travel <= allowed, (travel, allowed)
