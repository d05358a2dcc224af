"""The generated pick program against the physical cell when things go wrong: no cable, a cable too
thick for the jaws, a feed too fast for the cable. Each is one seeded trial, run as
`verifier.trial.verify.trial` runs it; the program's own result must name what happened."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pytest

from krlgen.generate.render import render_skill
from krlgen.model.cell import DETECTION_UNCERTAINTY_S, Cell, load_cell
from support import SAMPLES
from verifier.cell.physical_cell import CellSim, GraspState
from verifier.controller.kinematics import tcp_pose
from verifier.controller.krc import Controller, RunResult
from verifier.controller.motion import BRAKE_F_FACTOR
from verifier.krl.program_tree import load_tree
from verifier.trial.faults import faults_for
from verifier.trial.verify import sim_parameters

CELL = load_cell(SAMPLES / "cell.yaml")
RES_OK, RES_NOTHING, RES_TOO_LARGE, RES_GRASP_FAILED, RES_BAD_PARAM = 1, 2, 3, 4, 6


@dataclass
class Trial:
    result: RunResult
    data: dict
    grasp: GraspState
    switches: list[tuple[str, float, bool]]
    tcp_xy_mm: list[tuple[float, float, float]]  # (time, x, y) of the commanded TCP per tick
    end_xy_mm: tuple[float, float]


def pick(
    tmp_path: Path,
    cell: Cell,
    seed: int,
    v_feed: float | None = None,
    with_cable: bool = True,
    position_reading: str = "program",
    edit=lambda text: text,
    edit_dat=lambda text: text,
    must_run: bool = True,
    faults: tuple[str, ...] = (),
    mode: str = "AUT",
    override: int = 100,
    physical: Cell | None = None,
) -> Trial:
    """One trial of the generated PICK_DLO on the physical cell of `cell`; `edit` and
    `edit_dat` may change the text of the .src and the .dat first. The program must run without an error unless `must_run` is
    false."""
    for rel, content in render_skill(cell, "cell.yaml").items():
        if rel.endswith(".src"):
            content = edit(content.decode("ascii")).encode("ascii")
        elif rel.endswith(".dat"):
            content = edit_dat(content.decode("ascii")).encode("ascii")
        (tmp_path / Path(rel).name).write_bytes(content)
    physical = cell if physical is None else physical
    parameters = sim_parameters(physical, taught=cell)
    with CellSim(physical, seed, with_cable=with_cable, **parameters) as sim:
        controller = Controller(
            load_tree([tmp_path]),
            axes=sim.start_axes,
            input_delay_s=cell.simulation.input_delay,
            position_reading=position_reading,
            mode=mode,
            override=override,
        )
        injected = faults_for(cell, faults)
        sim.device_faults = injected
        sim.attach(controller)
        for fault in injected:
            fault.attach(controller, sim)
        path: list[tuple[float, float, float]] = []
        base, tool = cell.robot.base.frame, cell.robot.tool.frame

        def log_tcp(c: Controller) -> None:
            pose = tcp_pose(c.model, c.main_run.axes, base, tool)
            path.append((c.time_s, pose.x, pose.y))

        controller.tick_hooks.append(log_tcp)
        args = (cell.skill.v_scan, cell.skill.v_feed if v_feed is None else v_feed)
        result = controller.run("PICK_DLO", args, 60.0)
        assert result.status == "ok" or not must_run, result.error and result.error.text
        end = tcp_pose(controller.model, controller.main_run.axes, base, tool)
        return Trial(
            result,
            controller.data_lists(),
            sim.grasp(),
            list(sim.switches),
            path,
            (end.x, end.y),
        )


def interrupt_times(trial: Trial, number: int) -> list[float]:
    return [
        e["t"] for e in trial.result.events if e["kind"] == "interrupt" and e["number"] == number
    ]


def speed_at(trial: Trial, t: float) -> float:
    """The commanded TCP's speed (m/s) over the tick that ends at `t`."""
    times = [p[0] for p in trial.tcp_xy_mm]
    k = min(range(len(times)), key=lambda i: abs(times[i] - t))
    (t0, x0, y0), (t1, x1, y1) = trial.tcp_xy_mm[k - 1], trial.tcp_xy_mm[k]
    return math.hypot(x1 - x0, y1 - y0) / 1000.0 / (t1 - t0)


def test_a_cell_without_a_cable_ends_in_nothing_found_after_every_rescan(tmp_path):
    trial = pick(tmp_path, CELL, seed=0, with_cable=False)
    assert trial.data["PICK_RESULT"] == RES_NOTHING
    assert trial.data["PICK_SCANS"] == 1 + CELL.skill.rescans
    assert trial.switches == []  # neither barrier saw the gripper, the gallows or the arm
    assert not trial.grasp.held and trial.grasp.cable_in_jaws_mm is None
    assert trial.grasp.max_contact_force_n == 0.0
    start = CELL.skill.start
    assert trial.end_xy_mm == pytest.approx((start.x, start.y), abs=0.5)  # back at the start


def test_every_scan_of_a_new_line_runs_with_b1_ahead_of_the_jaws(tmp_path):
    # B1 sits DELTA_GRIPPER ahead of the jaws along +eta. A scan back along -eta on a line B1
    # has not seen would lead with the jaws, into a cable B1 cannot see on this surface (issue
    # 13): each rescan goes back along the empty line first and scans the next one along +eta.
    trial = pick(tmp_path, CELL, seed=0, with_cable=False)
    source = (tmp_path / "PICK_DLO.src").read_text().splitlines()
    routine = next(i for i, text in enumerate(source) if text.startswith("DEF SCAN_LIN("))
    scan_line = 1 + next(
        i for i, text in enumerate(source) if i > routine and text.strip() == "LIN P_TO"
    )
    spans = [
        (start["t"], end["t"])
        for start, end in zip(
            (
                e
                for e in trial.result.events
                if e["kind"] == "motion_start" and e["line"] == scan_line
            ),
            (
                e
                for e in trial.result.events
                if e["kind"] == "motion_end" and e["line"] == scan_line
            ),
            strict=True,
        )
    ]
    assert len(spans) == 1 + CELL.skill.rescans
    eta = CELL.eta

    def at(t: float) -> tuple[float, float]:
        return min(trial.tcp_xy_mm, key=lambda p: abs(p[0] - t))[1:]

    for begin, end in spans:
        (x0, y0), (x1, y1) = at(begin), at(end)
        along = (x1 - x0) * eta[0] + (y1 - y0) * eta[1]
        assert along == pytest.approx(CELL.skill.max_scan_length, abs=1.0)


def test_a_60_mm_cable_ends_in_object_too_large(tmp_path):
    # B1's pulse is narrower than a thick round cable (its flanks turn away from the lens and
    # send back little light): 60 mm gives a pulse well beyond what the guard allows. The
    # program is the sample's, for its 13 mm cable; a 60 mm one hangs there instead.
    thick = CELL.model_copy(update={"cable": CELL.cable.model_copy(update={"diameter": 60.0})})
    trial = pick(tmp_path, CELL, seed=1, physical=thick)
    assert trial.data["PICK_RESULT"] == RES_TOO_LARGE
    # B1 was still on when the guard ran out: DS_MAX passed within the scan, not in the jaws.
    guard = interrupt_times(trial, CELL.skill.interrupts.too_large)
    assert len(guard) == 1
    ends = interrupt_times(trial, CELL.skill.interrupts.b1_end)
    assert ends == [] or guard[0] < ends[0]  # the guard stopped it before B1's second edge
    assert any(b == "B1" and not on and t > guard[0] for b, t, on in trial.switches)
    assert interrupt_times(trial, CELL.skill.interrupts.b2_begin) == []  # never fed
    assert not trial.grasp.held
    assert trial.grasp.max_contact_force_n == 0.0  # the gripper never touched it


def test_a_feed_faster_than_the_palm_allows_is_refused_before_anything_moves(tmp_path):
    # 0.9 m/s, nine times the paper's feed: B2's second edge would come too late to stop the
    # cable before the palm (the method's error 3). V_FEED_MAX (0.14 m/s for the sample, from
    # the palm's 20 mm behind B2 and the 13 mm cable) refuses the call; before issue 13 the
    # skill fed at it and the palm struck the cable.
    trial = pick(tmp_path, CELL, seed=23, v_feed=0.9)
    assert trial.data["PICK_RESULT"] == RES_BAD_PARAM
    assert "DECL REAL V_FEED_MAX=0.14 " in render_skill(CELL, "cell.yaml")[
        "R1/Program/PICK_DLO.dat"
    ].decode("ascii")
    start = trial.tcp_xy_mm[0][1:]
    assert all(math.dist(start, p[1:]) < 1e-6 for p in trial.tcp_xy_mm)  # nothing moved
    assert not trial.grasp.palm_touched


def test_a_feed_that_pushes_the_cable_is_retried_slower(tmp_path):
    # Error 3 itself, with V_FEED_MAX raised by hand in the data list: at 0.9 m/s the palm
    # strikes the cable and sets it swinging; after the close B2 is clear, and the retry feeds
    # at RETRY_FEED_SCALE times the speed of the try before. (Most cables the palm strikes stay
    # between the jaws; this one, seed 23, is pushed out of them. Whether a later try holds it
    # depends on how it still swings; the program's result says what the cell holds.)
    trial = pick(
        tmp_path,
        CELL,
        seed=23,
        v_feed=0.9,
        edit_dat=lambda text: text.replace("V_FEED_MAX=0.14 ", "V_FEED_MAX=2.0 "),
    )
    assert trial.grasp.palm_touched
    tries = trial.data["PICK_TRIES"]
    assert tries >= 2
    feeds = interrupt_times(trial, CELL.skill.interrupts.b2_begin)
    assert len(feeds) >= 2 and len(feeds) in (tries, tries - 1)
    speeds = [speed_at(trial, t) for t in feeds]
    expected = [0.9 * CELL.skill.retry_feed_scale**k for k in range(len(feeds))]
    assert speeds[1:] == pytest.approx(expected[1:], rel=0.05)
    assert speeds[0] < 0.9  # the first still accelerating when the cable came
    if trial.data["PICK_RESULT"] == RES_OK:
        assert trial.grasp.held
    else:
        assert trial.data["PICK_RESULT"] in (RES_TOO_LARGE, RES_GRASP_FAILED)
        assert not trial.grasp.held


@pytest.mark.parametrize("seed", range(1, 5))
def test_at_the_fastest_feed_allowed_the_cable_stops_short_of_the_palm(tmp_path, seed):
    # V_FEED_MAX bounds the stop of a cable that hangs still while the jaws pass it: a jaw that
    # brushes the cable in the feed drags it along, and it may swing on into the palm after the
    # robot has stopped. A slow scan (0.1 m/s: about 1.3 mm of eta error, well within the
    # 3.5 mm either side of a 13 mm cable in 20 mm jaws) brings the jaws in about centred, so
    # that the stop decides.
    slow = CELL.model_copy(update={"skill": CELL.skill.model_copy(update={"v_scan": 0.1})})
    trial = pick(tmp_path, slow, seed=seed, v_feed=CELL.v_feed_max)
    assert CELL.v_feed_max == 0.14
    assert trial.data["PICK_RESULT"] == RES_OK and trial.data["PICK_TRIES"] == 1
    assert not trial.grasp.palm_touched and trial.grasp.in_prism


def test_the_papers_feed_needs_one_try_and_spares_the_palm(tmp_path):
    trial = pick(tmp_path, CELL, seed=9)
    assert trial.data["PICK_RESULT"] == RES_OK
    assert trial.data["PICK_TRIES"] == 1
    assert not trial.grasp.palm_touched and not trial.grasp.arm_touched
    assert trial.grasp.held and trial.grasp.in_prism


@pytest.mark.parametrize("reading", ["program", "motion"])
def test_the_start_pose_does_not_depend_on_the_frames_pos_act_is_read_in(tmp_path, reading):
    # $BASE and $TOOL are written, then P_START=$POS_ACT: in the frames just written, or in
    # those of the main run's last motion? Not documented (issue 13). The skill moves once in
    # the new frames first (PTP $AXIS_ACT), and then both readings agree.
    trial = pick(tmp_path, CELL, seed=9, position_reading=reading)
    start = CELL.skill.start
    p_start = trial.data["P_START"]
    assert (p_start["X"], p_start["Y"], p_start["Z"]) == pytest.approx(
        (start.x, start.y, start.z), abs=0.5
    )
    assert trial.data["PICK_RESULT"] == RES_OK and trial.grasp.held


def test_without_the_motion_in_the_new_frames_the_reading_would_decide_the_scan(tmp_path):
    trial = pick(
        tmp_path,
        CELL,
        seed=9,
        position_reading="motion",
        edit=lambda text: text.replace("  PTP $AXIS_ACT\r\n", ""),
        must_run=False,
    )
    start = CELL.skill.start
    p_start = trial.data["P_START"]
    off = math.dist((p_start["X"], p_start["Y"]), (start.x, start.y))
    assert off > 100.0  # read in the caller's frames: the first scan's goal is elsewhere
    assert trial.result.status == "error"
    assert "cannot be reached" in trial.result.error.text


@pytest.mark.parametrize(
    ("mode", "override", "seed"), [("T1", 10, 4), ("T1", 100, 4), ("AUT", 100, 1), ("AUT", 100, 4)]
)
def test_the_feeds_too_large_guard_stops_within_its_worst_case(tmp_path, mode, override, seed):
    # B2 latches on at the cable: only the guard stops the feed. It decides after DS_MAX and one
    # cycle's latch from where B2's first edge was latched (up to B2's response and the 14 ms
    # detection after the switch), plus B2's margin and the guard interrupt's own cycle, then
    # BRAKE F. The palm is 20 mm behind B2's beam: at 100 % the worst case is 21.65 mm and the
    # model stops at 19.25 or 20.45 mm by the cycle's phase (seed 4: the palm touches the cable,
    # 0.9 N); the cable's own 14.8 mm B2 pulse leaves the guard no room to decide sooner
    # (docs/cell-file.md, "Where the robot stops"). At 10 % the stop is 17.8 mm (issue 13).
    trial = pick(tmp_path, CELL, seed=seed, faults=("b2_latches_on",), mode=mode, override=override)
    assert trial.data["PICK_RESULT"] == RES_TOO_LARGE
    guard = interrupt_times(trial, CELL.skill.interrupts.too_large)
    switch = next(t for b, t, on in trial.switches if b == "B2" and on)
    assert guard and guard[-1] > interrupt_times(trial, CELL.skill.interrupts.b2_begin)[0] > switch
    at_switch = min(trial.tcp_xy_mm, key=lambda p: abs(p[0] - switch))[1:]
    path = trial.tcp_xy_mm
    standstill = next(
        k for k in range(1, len(path)) if path[k][0] > guard[-1] and path[k][1:] == path[k - 1][1:]
    )
    stop = math.dist(at_switch, path[standstill][1:])
    v_f, v = CELL.skill.v_feed, CELL.skill.v_feed * override / 100
    tick = 0.012
    late = CELL.barriers.b2.response_time + DETECTION_UNCERTAINTY_S
    worst = (
        CELL.skill.delta_s_max
        + 1000 * v_f * tick  # DS_LATCH, of the planned V_F
        + 1000 * v * (CELL.guard_margin("B2") + late + tick)
        + 1000 * v_f**2 / (2 * BRAKE_F_FACTOR * CELL.skill.acc_path)  # the same at any override
    )
    assert stop <= worst + 0.01
    assert stop > CELL.skill.delta_s_max + 1000 * v_f * tick  # it did not stop at DS_MAX
    if override == 10:
        assert not trial.grasp.palm_touched
