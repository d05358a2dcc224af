"""The main run: PTP, LIN and CIRC in 12 ms ticks, approximation, BRAKE, continue, RESUME's discard."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from krlgen.model.frames import Frame
from krlgen.model.robot import KR15
from verifier.controller.kinematics import KinematicsError
from verifier.controller.motion import (
    AXIS_RAMP_TIME_S,
    BRAKE_F_FACTOR,
    MainRun,
    MotionBlock,
    MotionParams,
    axis_acceleration_max,
)
from verifier.controller.paths import rotation_between

FLANGE_DOWN = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
TOOL = Frame(z=200.0)
BASE = Frame()
PARAMS = MotionParams(
    vel_cp=0.5,
    acc_cp=2.3,
    vel_ori=200.0,
    acc_ori=100.0,
    vel_axis=(100.0,) * 6,
    acc_axis=(50.0,) * 6,
    base=BASE,
    tool=TOOL,
)
TICK = 0.012


def robot() -> MainRun:
    return MainRun(KR15, FLANGE_DOWN)


def start_pose() -> Frame:
    return robot().pose(BASE, TOOL)


def moved(dx: float = 0.0, dy: float = 0.0, dz: float = 0.0, **angles: float) -> Frame:
    """The flange-down start pose shifted by dx, dy, dz (mm) and turned by da, db, dc (deg)."""
    s = start_pose()
    return Frame(
        s.x + dx,
        s.y + dy,
        s.z + dz,
        s.a + angles.get("da", 0.0),
        s.b + angles.get("db", 0.0),
        s.c + angles.get("dc", 0.0),
    )


def run(main: MainRun, max_ticks: int = 5000) -> list[tuple[tuple[float, ...], Frame, float]]:
    """Tick until at rest; per tick the axes, the TCP pose and the TCP speed."""
    trace = []
    for _ in range(max_ticks):
        if main.at_rest:
            return trace
        main.tick()
        trace.append((main.axes, main.pose(BASE, TOOL), main.speed_cp))
    raise AssertionError("the main run did not come to rest")


def distance_from_line(p, a, b) -> float:
    d = [b[i] - a[i] for i in range(3)]
    t = sum((p[i] - a[i]) * d[i] for i in range(3)) / sum(v * v for v in d)
    return math.dist(p, [a[i] + t * d[i] for i in range(3)])


def angle_deg(f: Frame, g: Frame) -> float:
    return math.degrees(rotation_between(f.rotation, g.rotation)[1])


# --- PTP ------------------------------------------------------------------------------------------


def test_ptp_axes_start_and_end_together_and_reach_the_target_exactly():
    main = robot()
    target = (30.0, -70.0, 100.0, 40.0, 60.0, -90.0)
    main.plan(MotionBlock("PTP", target, PARAMS))
    trace = [FLANGE_DOWN] + [axes for axes, _, _ in run(main)]
    first, last = [], []
    for i in range(6):
        steps = [k for k in range(1, len(trace)) if trace[k][i] != trace[k - 1][i]]
        first.append(steps[0])
        last.append(steps[-1])
    assert len(set(first)) == 1 and len(set(last)) == 1
    assert main.axes == target


def test_ptp_at_half_vel_axis_takes_twice_as_long_once_cruising_dominates():
    def duration(percent: float) -> float:
        main = MainRun(KR15, (-180.0, -90.0, 90.0, 0.0, 90.0, 0.0))
        params = replace(PARAMS, vel_axis=(percent,) * 6, acc_axis=(100.0,) * 6)
        main.plan(MotionBlock("PTP", (180.0, -90.0, 90.0, 0.0, 90.0, 0.0), params))
        return len(run(main)) * TICK

    slow, full = duration(50.0), duration(100.0)
    # Twice the cruise, but the shorter ramps at half speed save 1.5 ramp times of 100 %.
    assert 1.8 < slow / full < 2.0
    assert 2 * full - slow == pytest.approx(1.5 * AXIS_RAMP_TIME_S, abs=2 * TICK)


def test_ptp_leading_axis_runs_at_its_percent_speed():
    main = robot()
    params = replace(PARAMS, vel_axis=(40.0,) * 6)
    main.plan(MotionBlock("PTP", (120.0, -80.0, 80.0, 0.0, 90.0, 0.0), params))
    trace = [FLANGE_DOWN] + [axes for axes, _, _ in run(main)]
    a1 = max(abs(trace[k][0] - trace[k - 1][0]) for k in range(1, len(trace))) / TICK
    assert a1 == pytest.approx(0.4 * KR15.axis_speeds_deg_s[0], rel=1e-9)


# --- LIN, CIRC --------------------------------------------------------------------------------


def test_lin_keeps_the_tcp_on_the_straight_line():
    main = robot()
    a, target = start_pose(), moved(150.0, 250.0, -120.0)
    main.plan(MotionBlock("LIN", target, PARAMS))
    poses = [pose for _, pose, _ in run(main)]
    assert max(distance_from_line(p.position, a.position, target.position) for p in poses) < 0.01
    assert poses[-1].position == pytest.approx(target.position, abs=1e-9)


def test_lin_reaches_vel_cp():
    main = robot()
    main.plan(MotionBlock("LIN", moved(0.0, 400.0, -100.0), PARAMS))
    speeds = [v for _, _, v in run(main)]
    assert max(speeds) == pytest.approx(PARAMS.vel_cp, rel=1e-6)


def test_lin_interpolates_the_orientation_with_the_path():
    main = robot()
    a, target = start_pose(), moved(300.0, dz=-100.0, da=40.0, db=20.0)
    total = angle_deg(a, target)
    main.plan(MotionBlock("LIN", target, PARAMS))
    length = math.dist(a.position, target.position)
    for _, pose, _ in run(main):
        share = math.dist(a.position, pose.position) / length
        assert angle_deg(a, pose) == pytest.approx(share * total, abs=1e-6)
    assert angle_deg(main.pose(BASE, TOOL), target) < 1e-6


def test_lin_with_constant_orientation_keeps_the_start_orientation():
    main = robot()
    a = start_pose()
    params = replace(PARAMS, ori_type="CONSTANT")
    main.plan(MotionBlock("LIN", moved(200.0, da=40.0), params))
    assert max(angle_deg(a, pose) for _, pose, _ in run(main)) < 1e-6


def test_lin_with_a_fast_turn_is_slowed_to_the_axis_speed():
    main = robot()
    params = replace(PARAMS, vel_ori=2000.0, acc_ori=20000.0)
    main.plan(MotionBlock("LIN", moved(dc=0.0, da=170.0), params))
    trace = [FLANGE_DOWN] + [axes for axes, _, _ in run(main)]
    a6 = max(abs(trace[k][5] - trace[k - 1][5]) for k in range(1, len(trace))) / TICK
    assert 0.9 * KR15.axis_speeds_deg_s[5] < a6 <= KR15.axis_speeds_deg_s[5]


def test_circ_passes_the_auxiliary_point():
    main = robot()
    aux, target = moved(100.0, 100.0), moved(200.0)
    main.plan(MotionBlock("CIRC", target, replace(PARAMS, vel_cp=0.1), aux=aux))
    poses = [pose for _, pose, _ in run(main)]
    assert min(math.dist(p.position, aux.position) for p in poses) < 0.7  # 1.2 mm per tick
    centre = moved(100.0).position  # start, aux and target lie on a circle of radius 100
    assert max(abs(math.dist(p.position, centre) - 100.0) for p in poses) < 1e-6
    assert main.pose(BASE, TOOL).position == pytest.approx(target.position, abs=1e-9)


def test_circ_through_three_points_on_a_line_is_refused():
    main = robot()
    with pytest.raises(KinematicsError, match="CIRC not possible"):
        main.plan(MotionBlock("CIRC", moved(200.0), PARAMS, aux=moved(100.0)))


# --- approximation ------------------------------------------------------------------------------


def two_lins(approximation: str | None, params: MotionParams = PARAMS) -> list[float]:
    """TCP speeds from the first reaching $VEL.CP to the last, over a 90 deg corner."""
    main = robot()
    main.plan(MotionBlock("LIN", moved(200.0), params, approximation=approximation))
    main.plan(MotionBlock("LIN", moved(200.0, 200.0), params))
    speeds = [v for _, _, v in run(main)]
    cruising = [k for k, v in enumerate(speeds) if v > 0.99 * params.vel_cp]
    return speeds[cruising[0] : cruising[-1]]


def test_exact_stop_without_approximation_stops_between_blocks():
    assert min(two_lins(None)) == 0.0


def test_c_dis_blends_into_the_planned_next_block_without_stopping():
    speeds = two_lins("C_DIS", replace(PARAMS, apo_cdis=20.0))
    assert min(speeds) > 0.2
    assert max(speeds) <= PARAMS.vel_cp + 1e-9


def test_c_dis_is_an_exact_stop_when_the_next_block_comes_too_late():
    main = robot()
    corner = moved(200.0)
    main.plan(MotionBlock("LIN", corner, PARAMS, approximation="C_DIS"))
    while math.dist(main.pose(BASE, TOOL).position, corner.position) >= PARAMS.apo_cdis:
        main.tick()
    main.plan(MotionBlock("LIN", moved(200.0, 200.0), PARAMS))
    assert min(v for _, _, v in run(main)[:-1]) == 0.0


def test_c_ptp_blends_two_ptp_blocks():
    main = robot()
    main.plan(
        MotionBlock("PTP", (40.0, -90.0, 90.0, 0.0, 90.0, 0.0), PARAMS, approximation="C_PTP")
    )
    main.plan(MotionBlock("PTP", (40.0, -60.0, 60.0, 0.0, 90.0, 0.0), PARAMS))
    trace = [axes for axes, _, _ in run(main)]  # the first tick is the start at rest
    assert all(trace[k] != trace[k - 1] for k in range(1, len(trace)))
    assert main.axes == (40.0, -60.0, 60.0, 0.0, 90.0, 0.0)


# --- BRAKE, continue, discard ---------------------------------------------------------------------


def brake_at_cruise(fast: bool) -> tuple[MainRun, float]:
    """A LIN braked while cruising; the main run at standstill and the stopping distance."""
    main = robot()
    main.plan(MotionBlock("LIN", moved(0.0, 600.0), PARAMS))
    for _ in range(40):
        main.tick()
    at_brake = main.pose(BASE, TOOL).position
    main.brake(fast)
    while main.braking:
        main.tick()
    return main, math.dist(at_brake, main.pose(BASE, TOOL).position)


def test_brake_stops_on_the_path_and_records_pos_ret():
    main, _ = brake_at_cruise(False)
    a, b = start_pose().position, moved(0.0, 600.0).position
    stop = main.pose(BASE, TOOL)
    assert main.stopped_on_path and not main.moving
    assert distance_from_line(stop.position, a, b) < 0.01
    assert main.pos_ret.position == pytest.approx(stop.position, abs=1e-9)
    assert main.axis_ret == main.axes
    assert main.fifo  # the rest of the path is kept


def test_brake_stops_with_the_block_acceleration_and_brake_f_faster():
    _, normal = brake_at_cruise(False)
    _, fast = brake_at_cruise(True)
    v, a = PARAMS.vel_cp * 1000.0, PARAMS.acc_cp * 1000.0
    assert normal == pytest.approx(v * v / (2 * a), abs=v * TICK)
    assert fast == pytest.approx(v * v / (2 * a * BRAKE_F_FACTOR), abs=v * TICK)
    assert fast < normal


def test_continue_path_reaches_the_original_target():
    main, _ = brake_at_cruise(False)
    for _ in range(10):
        main.tick()
    assert main.stopped_on_path
    main.continue_path()
    a, b = start_pose().position, moved(0.0, 600.0).position
    poses = [pose for _, pose, _ in run(main)]
    assert max(distance_from_line(p.position, a, b) for p in poses) < 0.01
    assert main.pose(BASE, TOOL).position == pytest.approx(b, abs=1e-9)


def test_brake_during_a_blend_then_continue_reaches_the_last_target():
    main = robot()
    params = replace(PARAMS, apo_cdis=30.0)
    second = MotionBlock("LIN", moved(200.0, 200.0), params)
    main.plan(MotionBlock("LIN", moved(200.0), params, approximation="C_DIS"))
    main.plan(second)
    events = []
    while ("motion_start", second) not in events:
        main.tick()
        events += [(kind, block) for _, kind, block in main.events]
    assert len(main.fifo) == 2  # both blocks execute: the blend has begun
    main.brake(False)
    while main.braking:
        main.tick()
    main.continue_path()
    run(main)
    assert main.pose(BASE, TOOL).position == pytest.approx(second.target.position, abs=1e-9)


def test_discard_drops_rejected_blocks_and_plans_the_rest_from_the_stop_pose():
    main, _ = brake_at_cruise(True)
    last = MotionBlock("LIN", moved(300.0, 300.0), PARAMS, tag="keep")
    main.plan(MotionBlock("LIN", moved(300.0), PARAMS, tag="drop"))
    main.plan(last)
    braked = main.fifo[0]
    dropped = main.discard(lambda block: block.tag == "keep")
    assert dropped == [braked, main_block_tagged(dropped, "drop")]
    assert main.fifo == [last] and not main.stopped_on_path
    stop = main.pose(BASE, TOOL).position
    poses = [pose for _, pose, _ in run(main)]
    assert max(distance_from_line(p.position, stop, last.target.position) for p in poses) < 0.01


def main_block_tagged(blocks: list[MotionBlock], tag: str) -> MotionBlock:
    (block,) = [b for b in blocks if b.tag == tag]
    return block


def test_discard_keeps_a_block_that_is_still_moving():
    main = robot()
    first = MotionBlock("LIN", moved(200.0), PARAMS)
    main.plan(first)
    main.plan(MotionBlock("LIN", moved(200.0, 100.0), PARAMS))
    main.tick()
    assert len(main.discard(lambda block: False)) == 1
    assert main.fifo == [first]


# --- refused blocks -------------------------------------------------------------------------------


def test_unreachable_target_is_refused_when_planned():
    main = robot()
    with pytest.raises(KinematicsError, match="Target position cannot be reached"):
        main.plan(MotionBlock("LIN", moved(900.0), PARAMS))
    assert main.fifo == []


def test_ptp_beyond_a_software_limit_switch_is_refused():
    main = robot()
    with pytest.raises(KinematicsError, match=r"Software limit switch \+A1"):
        main.plan(MotionBlock("PTP", (190.0, -90.0, 90.0, 0.0, 90.0, 0.0), PARAMS))


def test_lin_through_the_wrist_singularity_is_refused():
    main = MainRun(KR15, (0.0, -90.0, 90.0, 0.0, 30.0, 0.0))
    target = MainRun(KR15, (0.0, -90.0, 90.0, 0.0, -30.0, 0.0)).pose(BASE, TOOL)
    with pytest.raises(KinematicsError, match="Wrist axis singularity"):
        main.plan(MotionBlock("LIN", target, PARAMS))


# --- limits and events ----------------------------------------------------------------------------


def test_velocities_never_exceed_the_limits():
    main = robot()
    fast = replace(PARAMS, vel_cp=2.0, acc_cp=5.0)
    main.plan(
        MotionBlock("PTP", (20.0, -80.0, 80.0, 10.0, 70.0, 0.0), PARAMS, approximation="C_PTP")
    )
    main.plan(MotionBlock("LIN", moved(100.0, 300.0, -200.0), fast, approximation="C_DIS"))
    main.plan(MotionBlock("LIN", moved(-100.0, -300.0, -100.0, da=30.0), fast))
    trace = [FLANGE_DOWN] + [axes for axes, _, _ in run(main)]
    axis_speed = [
        max(abs(trace[k][i] - trace[k - 1][i]) for k in range(1, len(trace))) / TICK
        for i in range(6)
    ]
    for speed, limit in zip(axis_speed, KR15.axis_speeds_deg_s, strict=True):
        assert speed <= limit * (1 + 1e-9)
    main.plan(MotionBlock("LIN", moved(300.0), fast))
    assert max(v for _, _, v in run(main)) <= fast.vel_cp + 1e-9


def test_ptp_acceleration_stays_within_acc_axis():
    main = robot()
    main.plan(MotionBlock("PTP", (90.0, -60.0, 60.0, 90.0, 30.0, 90.0), PARAMS))
    trace = [FLANGE_DOWN, FLANGE_DOWN] + [axes for axes, _, _ in run(main)]
    limits = [0.5 * a for a in axis_acceleration_max(KR15)]
    for k in range(2, len(trace)):
        for i in range(6):
            acc = (trace[k][i] - 2 * trace[k - 1][i] + trace[k - 2][i]) / TICK**2
            assert abs(acc) <= limits[i] * (1 + 1e-6)


def test_events_report_the_start_and_end_of_each_block():
    main = robot()
    first = MotionBlock("PTP", (10.0, -90.0, 90.0, 0.0, 90.0, 0.0), PARAMS)
    second = MotionBlock("LIN", moved(100.0), PARAMS)
    main.plan(first)
    main.plan(second)
    run(main)
    events = main.events
    assert [(kind, block) for _, kind, block in events] == [
        ("motion_start", first),
        ("motion_end", first),
        ("motion_start", second),
        ("motion_end", second),
    ]
    times = [t for t, _, _ in events]
    assert times == sorted(times) and times[-1] == pytest.approx(main.time_s)
    assert main.events == []
