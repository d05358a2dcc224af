"""The physical cell: the settled cable, the barriers seeing it, the jaws holding it, the arm
following the axes, and the generated pick program run against it on the controller model.
Everything is seeded."""

from __future__ import annotations

import math
import multiprocessing
import os
from pathlib import Path

import numpy as np
import pytest

from krlgen.generate.render import render_skill
from krlgen.model.cell import load_cell
from krlgen.model.frames import Frame
from support import SAMPLES
from verifier.cell.arm import Arm
from verifier.cell.bullet import BulletClient, pb
from verifier.cell.cable import STILL_STEPS, hanging_bend, settle
from verifier.cell.gripper import Gripper
from verifier.cell.physical_cell import CellSim, Physics
from verifier.controller.kinematics import flange_pose, link_frames, solve, start_axes
from verifier.controller.krc import Controller
from verifier.krl.program_tree import load_tree

CELL = load_cell(SAMPLES / "cell.yaml")
TICK = 0.012
SEED = 1


def with_surface(surface: str):
    return CELL.model_copy(update={"cable": CELL.cable.model_copy(update={"surface": surface})})


@pytest.fixture(scope="module")
def sim():
    with CellSim(CELL, seed=SEED) as s:
        yield s


def path_axes(sim: CellSim, points: list[tuple[float, float]]) -> list[tuple[float, ...]]:
    """The axes that put the TCP at each (x, y) of the base frame, at the start's height and
    orientation."""
    start = CELL.skill.start.frame
    axes = sim.start_axes
    out = []
    for x, y in points:
        pose = Frame(x, y, start.z, start.a, start.b, start.c)
        axes = tuple(
            solve(sim.model, pose, CELL.robot.base.frame, CELL.robot.tool.frame, near=axes)
        )
        out.append(axes)
    return out


def line(a: tuple[float, float], b: tuple[float, float], v: float) -> list[tuple[float, float]]:
    """Points from a to b (mm) at v (m/s), one per tick."""
    n = max(1, math.ceil(math.dist(a, b) / (v * 1000 * TICK)))
    return [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n + 1)]


def drive(sim: CellSim, axes: list[tuple[float, ...]], t0: float = 0.0) -> float:
    for k, a in enumerate(axes):
        sim.follow(t0 + TICK * k, a)
    return t0 + TICK * (len(axes) - 1)


def scan(sim: CellSim, v: float, xi_mm: float = 0.0) -> list[tuple[str, float, bool]]:
    """Sweep the open gripper along eta from the start pose (moved by xi_mm along xi)."""
    start = CELL.skill.start
    axes = path_axes(sim, line((start.x + xi_mm, start.y), (start.x + xi_mm, start.y + 300), v))
    sim.reset(axes[0])
    drive(sim, axes)
    return [s for s in sim.switches if s[0] == "B1"]


def test_the_settled_cable_hangs_below_the_fixture_with_its_drawn_bend(sim):
    c, tol = CELL.gallows, CELL.gallows.fixture_tolerance
    for value, nominal, spread in zip(
        sim.fixture_mm, (c.fixture.x, c.fixture.y, c.fixture.z), (tol.x, tol.y, tol.z)
    ):
        assert abs(value - nominal) <= spread
    assert abs(sim.bend_deg - CELL.cable.rest_bend) <= CELL.cable.bend_uncertainty
    points = sim.cable.polyline()
    fixture_world = np.array(sim.fixture_mm) / 1000 + [1.0, -0.25, 0.0]  # the sample's $BASE
    assert points[0] == pytest.approx(fixture_world, abs=1e-6)  # float32 link states
    assert np.all(np.diff(points[:, 2]) < 0)  # hanging down all the way
    length = np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))
    assert length == pytest.approx(CELL.cable.length / 1000, rel=0.01)
    # The free end leans towards the drawn bend's heading, and it is at rest.
    offset = points[-1, :2] - points[0, :2]
    heading = math.radians(sim.bend_heading_deg)
    assert offset @ (math.cos(heading), math.sin(heading)) > 0.02
    assert sim.cable.kinetic_energy() < 1e-6


def test_a_larger_drawn_bend_moves_the_free_end_further_out():
    ends = []
    for bend in (0.0, 60.0):
        cell = CELL.model_copy(
            update={
                "cable": CELL.cable.model_copy(update={"rest_bend": bend, "bend_uncertainty": 0})
            }
        )
        with CellSim(cell, seed=SEED) as s:
            points = s.cable.polyline()
            ends.append(np.linalg.norm(points[-1, :2] - points[0, :2]))
    assert ends[0] < 0.005
    assert ends[1] > 0.03


def bent_cell(bend: float, stiffness: float | None = None, mass: float | None = None):
    """The sample cell with a cable of this rest bend (deg, no spread), bending stiffness and
    mass per length."""
    update = {"rest_bend": bend, "bend_uncertainty": 0}
    if stiffness is not None:
        update["bending_stiffness"] = stiffness
    if mass is not None:
        update["mass_per_length"] = mass
    return CELL.model_copy(update={"cable": CELL.cable.model_copy(update=update)})


def let_go_from_rest(cable) -> None:
    """Put the cable back in its rest shape (every joint unturned), at rest."""
    cable.client.resetJointStatesMultiDof(
        cable.body,
        cable.joints,
        targetValues=[[0.0, 0.0, 0.0, 1.0]] * cable.n,
        targetVelocities=[[0.0, 0.0, 0.0]] * cable.n,
    )


@pytest.mark.parametrize(
    ("bend", "stiffness", "seed"),
    [
        (None, None, 1),
        (None, None, 2),
        (None, None, 3),
        (150.0, None, 1),
        (60.0, 0.005, 1),
        (60.0, 0.5, 1),
    ],
)
def test_the_cable_is_put_where_it_hangs_still_and_stays_there(bend, stiffness, seed):
    # The settled cable is the static equilibrium of its springs and gravity (Cable.hang_still):
    # settling ends after STILL_STEPS steps, and 0.8 s more of physics leaves every point of
    # it where it was, within a micrometre (a wrong equilibrium falls or swings away at once).
    cell = CELL if bend is None else bent_cell(bend, stiffness)
    with CellSim(cell, seed=seed) as s:
        cable = s.cable
        assert settle(s.client, cable, s.physics.dt_s) == STILL_STEPS
        before = cable.polyline()
        for _ in range(200):
            cable.apply_bending()
            s.client.stepSimulation()
        assert np.linalg.norm(cable.polyline() - before, axis=1).max() < 1e-6


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_cable_let_go_from_its_rest_shape_comes_to_where_the_static_solve_puts_it(seed):
    # The reference: the cable let go from its rest shape and settled by the physics alone
    # (kinetic damping, some 200 steps) ends within half a millimetre of the solved shape, the
    # kinetic damping's residual (0.07 to 0.4 mm measured over eight seeds).
    with CellSim(CELL, seed=seed) as s:
        cable = s.cable
        assert cable.hang_still()
        solved = cable.polyline()
        let_go_from_rest(cable)
        assert np.linalg.norm(cable.polyline() - solved, axis=1).max() > 0.01  # let go from rest
        steps = settle(s.client, cable, s.physics.dt_s, from_rest=True)
        assert steps > 100
        assert np.linalg.norm(cable.polyline() - solved, axis=1).max() < 0.0005


@pytest.mark.parametrize(
    ("stiffness", "mass"), [(0.05, 0.25), (0.2, 0.25), (2.0, 0.25), (0.02, 0.05)]
)
def test_a_stiffer_or_lighter_cable_let_go_from_rest_comes_to_rest(stiffness, mass):
    # The explicit bending springs at 4 ms are stable only up to a spring frequency (the
    # samples' cables: 75 and 85 rad/s). A cable stiffer or lighter than those, with its links'
    # inertia raised x100 only, never came to rest in settle_s and, put at its equilibrium,
    # swung away (0.3-0.7 m in 0.8 s at 0.05-0.5 N m^2); its inertia is now raised until its
    # springs swing no faster than CableModel.max_spring_rad_s.
    with CellSim(bent_cell(60.0, stiffness, mass), seed=SEED) as s:
        cable = s.cable
        let_go_from_rest(cable)
        limit = round(cable.model.settle_s / s.physics.dt_s)
        assert settle(s.client, cable, s.physics.dt_s, from_rest=True) < limit
        assert cable.kinetic_energy() < cable.rest_energy


def test_the_hanging_solve_keeps_a_stiff_chain_bent_and_hangs_a_limp_one_straight_down():
    rest = np.full(20, math.radians(40) / 19)
    rest[0] = 0.0
    weight = 0.25 * 0.035 * 9.81
    stiff, solved = hanging_bend(rest, 1e6, 0.035, weight)
    assert solved
    assert np.abs(stiff).max() < 1e-5  # its rest shape
    limp, solved = hanging_bend(rest, 1e-4, 0.035, weight)
    assert solved
    assert abs(math.degrees(np.cumsum(limp + rest)[-1])) < 1.0  # the free end's link: vertical


def test_b1_switches_on_and_off_as_the_gripper_sweeps_past_the_cable(sim):
    switches = scan(sim, 0.2)
    assert [s[2] for s in switches] == [True, False]
    on, off = (s[1] for s in switches)
    # Where the TCP was at the middle of the two switchings, against where B1's line of sight
    # meets the cable: late by the response time, in the direction of the scan.
    middle = CELL.skill.start.y + 200 * (on + off) / 2
    cable_y = sim.cable_at(CELL.skill.start.z + CELL.barriers.b1.offset.z)[1]
    seen_at = cable_y - CELL.barriers.b1.offset.eta - 80 * math.tan(math.radians(2))
    assert 0.0 < middle - seen_at < 0.2 * 30  # at most 30 ms late at 0.2 m/s


def test_b1_switches_on_later_on_black_tape_than_on_white_pvc(sim):
    black_on = scan(sim, 0.2)[0][1]
    with CellSim(with_surface("white_pvc"), seed=SEED) as white:
        white_switches = scan(white, 0.2)
    assert [s[2] for s in white_switches] == [True, False]
    assert white_switches[0][1] < black_on
    assert white_switches[1][1] - white_switches[0][1] > 0  # and the pulse is there


def test_b1_sees_nothing_beyond_its_range(sim):
    # The start moved 30 mm back: the cable is about 110 mm from the lens, beyond range_max.
    assert scan(sim, 0.2, xi_mm=-30.0) == []


def approach(sim: CellSim, v: float = 0.1) -> tuple[float, float]:
    """Feed the open gripper along xi onto the cable's real place, the TCP ending on the cable."""
    x, y = sim.cable_at(CELL.skill.start.z)
    axes = path_axes(sim, line((x - 60.0, y), (x, y), v))
    sim.reset(axes[0])
    return drive(sim, axes + [axes[-1]] * 5), axes[-1]


def test_b2_is_blocked_while_the_cable_is_between_the_jaws(sim):
    t_end, _ = approach(sim)
    switches = [s for s in sim.switches if s[0] == "B2"]
    assert [s[2] for s in switches] == [True]
    # The beam crosses the TCP: blocked when the cable's near side reaches it, 6.5 mm before
    # its centre does, at 0.1 m/s about 65 ms before the end of the feed (+- a physics step).
    feed_end = t_end - 5 * TICK
    assert feed_end - switches[0][1] == pytest.approx(0.065, abs=0.01)
    assert sim.grasp().cable_in_jaws_mm[1] == pytest.approx(0.0, abs=1.0)


def test_closed_jaws_hold_the_cable_in_the_prism_and_pull_it_along(sim):
    t, axes = approach(sim)
    x, y = sim.cable_at(CELL.skill.start.z)
    sim.command_gripper(opening=False, closing=True)
    t = drive(sim, [axes] * 30, t)
    state = sim.grasp()
    assert state.held and state.in_prism
    assert 0 < state.max_contact_force_n < 3 * CELL.gripper.force_limit
    assert state.jaw_gap_mm < CELL.cable.diameter
    # Pull 30 mm back along xi at 0.1 m/s: the held cable goes with the gripper.
    back = path_axes(sim, line((x, y), (x - 30.0, y), 0.1))
    drive(sim, [*back, *[back[-1]] * 10], t)
    state = sim.grasp()
    assert state.held and state.in_prism
    assert state.cable_xy_mm[0] == pytest.approx(x - 30.0, abs=2.0)


def test_a_seed_gives_bit_identical_trials():
    runs = []
    for _ in range(2):
        with CellSim(CELL, seed=7) as s:
            scan(s, 0.4)
            first = (list(s.switches), list(s.trace), s.cable.polyline().tobytes())
            scan(s, 0.4)  # again after restoring the settled state
            runs.append((first, (list(s.switches), list(s.trace), s.cable.polyline().tobytes())))
    assert runs[0] == runs[1]
    assert runs[0][0] == runs[0][1]


def test_a_reused_physics_server_gives_the_trial_of_a_new_one():
    # A closed cell's DIRECT server is emptied and kept for the next cell of the process
    # (BulletClient): what ran on it before must leave nothing behind.
    while BulletClient._idle:
        pb.disconnect(BulletClient._idle.pop()[1])

    def seven() -> tuple:
        with CellSim(CELL, seed=7) as s:
            scan(s, 0.4)
            return s.client.id, list(s.switches), list(s.trace), s.cable.polyline().tobytes()

    new_server, *fresh = seven()
    assert BulletClient._idle == [(os.getpid(), new_server)]
    with CellSim(with_surface("black_tape"), seed=3) as other:  # another cell, another scan
        assert other.client.id == new_server
        scan(other, 0.8)
        approach(other)
    reused, *again = seven()
    assert reused == new_server
    assert again == fresh


def _client_id_in_a_fork() -> int:
    return BulletClient().id


def test_a_forked_process_connects_its_own_server():
    # A sweep's workers are forked: a server the parent kept is copied into each, and two
    # processes must not take the same copy for their own.
    with CellSim(CELL, seed=7):
        pass
    ((_, kept),) = BulletClient._idle
    with multiprocessing.get_context("fork").Pool(1) as pool:
        assert pool.apply(_client_id_in_a_fork) != kept
    assert BulletClient._idle == [(os.getpid(), kept)]


class StepCount:
    """Counts the physics steps of a CellSim's client."""

    def __init__(self, sim: CellSim):
        self.steps = 0
        step = sim.client.stepSimulation

        def counted():
            self.steps += 1
            step()

        sim.client.stepSimulation = counted


def test_a_scan_past_a_resting_cable_costs_few_physics_steps_and_sees_the_same():
    # The scan passes the cable 40 mm off: it hangs still, nothing comes near it, so the cell
    # steps no physics for most of the scan; B1 sees what it sees when every step is stepped.
    seen = {}
    for skip in (False, True):
        with CellSim(CELL, seed=SEED, physics=Physics(skip_while_resting=skip)) as s:
            count = StepCount(s)
            switches = scan(s, 0.2)
            seen[skip] = (switches, count.steps, len(s.trace))
    (stepped, every, traced), (resting, few, traced_resting) = seen[False], seen[True]
    assert traced == traced_resting == every  # the barriers looked at every step either way
    assert few < every / 4
    assert [s[2] for s in resting] == [s[2] for s in stepped] == [True, False]
    for (_, t_rest, _), (_, t_step, _) in zip(resting, stepped, strict=True):
        # Within 1 mm of the cable's place at 0.2 m/s: stepped, the settled cable still creeps
        # (its links under 1 mm/s), which the resting cell leaves out.
        assert t_rest == pytest.approx(t_step, abs=0.005)


@pytest.mark.parametrize("beside_mm", [8.0, 0.0], ids=["a-jaw-strikes-it", "it-enters-the-jaws"])
def test_a_resting_cable_is_touched_as_when_every_step_is_stepped(beside_mm):
    # The open gripper is fed along xi at 0.1 m/s through the resting cable: 8 mm beside it a
    # jaw's tip strikes it head-on, centred the cable passes between the jaws until the palm
    # meets it. Resting, the cell steps the physics only once the robot could come within
    # REST_CLEARANCE_M of the cable in a tick: the touch comes at the same physics step, with
    # the same force, and leaves the cable where it leaves it when every step is stepped.
    seen = {}
    for skip in (False, True):
        with CellSim(CELL, seed=SEED, physics=Physics(skip_while_resting=skip)) as s:
            x, y = s.cable_at(CELL.skill.start.z)
            axes = path_axes(s, line((x - 60.0, y + beside_mm), (x + 15.0, y + beside_mm), 0.1))
            s.reset(axes[0])
            count = StepCount(s)
            touch = []
            watch = s._watch_contacts

            def watching(s=s, count=count, touch=touch, watch=watch):
                watch()
                if not touch and (s.jaw_touched_before_grip or s.palm_touched):
                    touch.append((s.time_s, count.steps, s.max_contact_force_n))

            s._watch_contacts = watching
            drive(s, axes)
            seen[skip] = (touch, s.cable.polyline())
    (touch_stepped, line_stepped), (touch_resting, line_resting) = seen[False], seen[True]
    assert len(touch_stepped) == len(touch_resting) == 1
    (t_stepped, steps_stepped, force_stepped), (t_resting, steps_resting, force_resting) = (
        touch_stepped[0],
        touch_resting[0],
    )
    assert t_resting == pytest.approx(t_stepped, abs=1e-9)
    assert force_resting == pytest.approx(force_stepped, rel=1e-3)
    assert np.linalg.norm(line_resting - line_stepped, axis=1).max() < 1e-5
    if beside_mm:  # nothing near the cable until the jaw's tip: a few ticks stepped before it
        assert steps_resting <= 20 < steps_stepped / 4


def test_a_swinging_cable_is_stepped_while_it_swings(sim):
    # The robot stands at the start, 40 mm and more from the cable, which a push has set
    # swinging (about 5 mm/s): the cell steps it at every tick, as it would not if it hung still.
    sim.reset()
    cable = sim.cable
    count = StepCount(sim)
    sim.follow(TICK, sim.start_axes)
    assert count.steps == 0  # settled, and nothing near it: not stepped
    sim.reset()
    for joint in cable.joints[1:]:
        q = sim.client.getJointStateMultiDof(cable.body, joint)[0]
        sim.client.resetJointStateMultiDof(cable.body, joint, q, [0.0, 0.01, 0.0])
    moved = []
    for k in range(1, 41):  # 0.5 s
        before = cable.polyline()
        sim.follow(TICK * k, sim.start_axes)
        moved.append(float(np.linalg.norm(cable.polyline() - before, axis=1).max()))
    assert count.steps == 40 * 3
    assert min(moved) > 1e-5


def shape_points(client, body: int, link: int) -> np.ndarray:
    """Points on a link's collision shapes, in the link's frame (m): each box's corners, each
    cylinder's two rims."""
    points = []
    for shape in client.getCollisionShapeData(body, link):
        kind, size, position, orientation = shape[2], shape[3], shape[5], shape[6]
        if kind == pb.GEOM_BOX:
            local = [
                [sx * size[0] / 2, sy * size[1] / 2, sz * size[2] / 2]
                for sx in (-1, 1)
                for sy in (-1, 1)
                for sz in (-1, 1)
            ]
        else:
            length, radius = size[0], size[1]
            local = [
                [radius * math.cos(a), radius * math.sin(a), sz * length / 2]
                for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)
                for sz in (-1, 1)
            ]
        turn = np.array(pb.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        points.extend(np.array(local) @ turn.T + position)
    return np.array(points)


def longest_path(s: CellSim, start: np.ndarray, move: np.ndarray) -> float:
    """The longest path (m) any point on the arm's and the gripper's shapes takes while the
    axes move from `start` by `move` (deg), followed in ten steps."""
    bodies = [(s.arm.body, link) for link in range(Arm.FLANGE + 1)]
    bodies += [(s.gripper.body, link) for link in (Gripper.TCP, *Gripper.JAWS)]
    local = [shape_points(s.client, body, link) for body, link in bodies]
    paths = [np.zeros(len(points)) for points in local]
    before = None
    for k in range(11):
        axes = start + move * k / 10
        s.arm.place(axes)
        s.gripper.place(s._joints(axes))
        now = []
        for (body, link), points in zip(bodies, local, strict=True):
            state = s.client.getLinkState(body, link, computeForwardKinematics=1)
            turn = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            now.append(points @ turn.T + state[4])
        if before is not None:
            for path, a, b in zip(paths, before, now, strict=True):
                path += np.linalg.norm(b - a, axis=1)
        before = now
    return max(float(path.max()) for path in paths)


def test_no_point_of_the_robot_moves_farther_than_each_axis_turn_times_its_reach():
    # The resting cable's clearance is used up by the robot's travel, bounded by the axes' turns
    # times their reach (Arm.reach_m): in seeded poses within 60 deg of the start, no point on
    # the arm's or the gripper's shapes travels farther while one axis turns by 1 deg, or all
    # by up to 3 deg; and for each axis some pose comes near its bound (A4 and A5 within
    # 0.1 %, A1 and A2 within 25 %, A6 a cylinder in its box's corners, 71 %).
    rng = np.random.default_rng(5)
    tightest = np.zeros(6)
    with CellSim(CELL, seed=SEED) as s:
        for _ in range(8):
            start = np.array(s.start_axes) + rng.uniform(-60, 60, 6)
            for axis in range(6):
                move = np.zeros(6)
                move[axis] = 1.0
                bound = math.radians(1.0) * s._reach_m[axis]
                longest = longest_path(s, start, move)
                assert longest <= bound + 1e-9
                tightest[axis] = max(tightest[axis], longest / bound)
            move = rng.uniform(-3, 3, 6)
            assert longest_path(s, start, move) <= np.abs(np.radians(move)) @ s._reach_m + 1e-9
    assert np.all(tightest >= (0.7, 0.7, 0.9, 0.99, 0.99, 0.65))


def test_the_clearance_of_a_resting_cable_skips_only_bodies_beyond_its_range(sim):
    # While the cable rests, a body whose broadphase box lies beyond CLEARANCE_RANGE_M of the
    # cable's box is not asked about (CellSim._near_resting_cable): the clearance must be what
    # asking every body gives, far and near.
    def asked_every_body() -> float:
        nearest = sim.CLEARANCE_RANGE_M
        for body in (sim.gripper.body, sim.arm.body):
            points = sim.client.getClosestPoints(sim.cable.body, body, nearest)
            if points:
                nearest = min(nearest, *(point[8] for point in points))
        return nearest

    x, y = sim.cable_at(CELL.skill.start.z)
    skipped = []
    for d in (400.0, 150.0, 100.0, 80.0, 70.0, 60.0, 50.0):
        (axes,) = path_axes(sim, [(x - d, y)])
        sim.reset(axes)
        sim.follow(TICK, axes)
        assert sim._resting
        skipped.append(len(sim._near_resting_cable((sim.gripper.body, sim.arm.body))))
        assert sim._clearance(sim.CLEARANCE_RANGE_M) == asked_every_body()
    assert skipped[0] == 0 and skipped[-1] > 0  # far, nothing asked; near, the gripper
    # A shorter look (the robot near: is anything within this tick's need?) finds the same.
    full = sim._clearance(sim.CLEARANCE_RANGE_M)
    assert full < sim.CLEARANCE_RANGE_M
    for within in (full / 2, full + 0.002, full + 0.01):
        assert sim._clearance(within) == min(within, full)


def test_the_barriers_see_a_resting_cable_as_bullets_boxes_let_them(sim, monkeypatch):
    # While the cable rests, the barriers ask in the TCP frame whether a ray may meet it
    # (BarrierSight.may_cross) instead of asking Bullet's broadphase: over poses in front of,
    # beside and around the cable, what they see must be what the broadphase's way gives, and
    # the near misses of the broadphase's boxes must mostly cost no ray test.
    sim.reset()
    sim.follow(TICK, sim.start_axes)
    assert sim._resting
    resting = sim._resting_cable()
    casts = []
    cast = sim.client.rayTestBatch

    def counted(*args, **kwargs):
        casts.append(1)
        return cast(*args, **kwargs)

    monkeypatch.setattr(sim.client, "rayTestBatch", counted)
    x, y = sim.cable_at(CELL.skill.start.z)
    seen = skipped = 0
    for xi in (-250.0, -100.0, -40.0, 0.0):
        for axes in path_axes(sim, line((x + xi, y - 150), (x + xi, y + 150), 0.5)):
            pose = sim.tcp_world(axes)
            r, p = pose[:3, :3], pose[:3, 3] * 0.001
            before = len(casts)
            boxes = sim.sight.look(r, p)
            by_boxes = len(casts) - before
            before = len(casts)
            (may_cross,) = sim.sight.may_cross(resting, r[None], p[None])
            assert sim.sight.look(r, p, bool(may_cross)) == boxes
            skipped += by_boxes - (len(casts) - before)
            seen += boxes != (None, 0.0)
    assert seen >= 10 and skipped >= 20


def test_a_cell_nothing_renders_has_placeholder_looks_and_the_same_physics():
    # Without visuals (a trial without --report) no body's looks are drawn from its collision
    # shapes (PyBullet tessellates each capsule into a hull for that); the cable hangs and is
    # seen bit for bit as in the cell that can be rendered.
    seen = {}
    for visuals in (True, False):
        with CellSim(CELL, seed=SEED, visuals=visuals) as s:
            looks = s.client.getVisualShapeData(s.cable.body)
            switches = scan(s, 0.2)
            seen[visuals] = ({look[2] for look in looks}, s.cable.polyline(), switches, s.trace)
    (drawn, line, switches, trace), (placeholder, line_p, switches_p, trace_p) = (
        seen[True],
        seen[False],
    )
    assert drawn == {pb.GEOM_CAPSULE} and placeholder == {pb.GEOM_BOX}
    assert np.array_equal(line, line_p)
    assert switches == switches_p and trace == trace_p


def test_reset_brings_back_the_cable_as_it_hung_after_the_robot_moved_it():
    # The settled cell is saved only when the physics first steps (nothing moves the cable
    # before that): a reset after the arm swept through the cable, after a grasp and after
    # a reset puts it back bit for bit where it hung when the cell was built.
    with CellSim(CELL, seed=SEED) as s:
        built = s.cable.polyline()
        s.reset()
        assert np.array_equal(s.cable.polyline(), built)
        x, y = s.cable_at(CELL.skill.start.z)
        axes = path_axes(s, line((x + 280, y - 150), (x + 280, y + 150), 0.2))
        for _ in range(2):
            s.reset(axes[0])
            drive(s, axes)
            assert s.grasp().arm_touched
            assert np.linalg.norm(s.cable.polyline() - built, axis=1).max() > 0.05
            s.reset()
            assert np.array_equal(s.cable.polyline(), built)
    # A cell built for one trial saves nothing: reset before it steps, never after.
    with CellSim(CELL, seed=SEED, once=True) as s:
        s.reset(axes[0])
        drive(s, axes)
        assert s._settled is None
        with pytest.raises(RuntimeError, match="one trial"):
            s.reset()


def test_a_different_seed_draws_a_different_cable(sim):
    with CellSim(CELL, seed=SEED + 1) as other:
        assert other.fixture_mm != sim.fixture_mm
        assert other.bend_deg != sim.bend_deg
        assert not np.array_equal(other.cable.polyline(), sim.cable.polyline())


def test_the_generated_program_picks_the_physical_cable(tmp_path: Path, sim):
    for rel, content in render_skill(CELL, "cell.yaml").items():
        (tmp_path / Path(rel).name).write_bytes(content)
    controller = Controller(load_tree([tmp_path]), axes=start_axes(CELL))
    sim.attach(controller)
    args = (CELL.skill.v_scan, CELL.skill.v_feed)
    result = controller.run("PICK_DLO", args, until_s=30.0)
    assert result.status == "ok", result.error and result.error.text
    assert controller.data_lists()["PICK_RESULT"] == 1
    state = sim.grasp()
    assert state.held and state.in_prism
    assert not state.palm_touched and not state.arm_touched
    grip = controller.data_lists()["P_GRIP"]
    assert math.dist((grip["X"], grip["Y"]), state.cable_xy_mm) < 3.0
    kinds = {e["kind"] for e in result.events}
    assert "interrupt" in kinds and "input" in kinds


@pytest.mark.parametrize("skip", [False, True], ids=["stepped", "resting"])
def test_the_gripper_stands_at_the_axes_when_the_barriers_look(skip):
    # The barriers look at the end of each physics step: from where the controller's axes put
    # the TCP at that time (interpolated within the tick), not one step (4 ms, 0.8 mm at
    # 0.2 m/s) ahead of them. Stepped, the gripper's body stands there; resting, the cell
    # computes the pose, and places the body at the tick's end.
    start = CELL.skill.start
    with CellSim(CELL, seed=SEED, physics=Physics(skip_while_resting=skip)) as s:
        axes = path_axes(s, line((start.x, start.y), (start.x, start.y + 300), 0.2))
        s.reset(axes[0])
        looked = []
        sense = s._sense

        def looking(r=None, p=None, may_cross=None):
            if p is None:
                p = s.gripper.tcp()[1]
            looked.append((s.time_s, p * 1000))
            sense(r, p, may_cross)

        s._sense = looking
        worst_body = 0.0
        for k, a in enumerate(axes):
            s.follow(TICK * k, a)
            body = s.gripper.tcp()[1] * 1000
            worst_body = max(worst_body, float(np.linalg.norm(body - s.tcp_world(a)[:3, 3])))
        worst = 0.0
        for time_s, p in looked:
            tick, within = divmod(time_s / TICK, 1.0)
            k = int(tick) if within > 1e-6 else int(tick) - 1
            within = (time_s - TICK * k) / TICK
            a = np.array(axes[k]) + (np.array(axes[k + 1]) - axes[k]) * within
            worst = max(worst, float(np.linalg.norm(p - s.tcp_world(a)[:3, 3])))
        assert len(looked) == 3 * (len(axes) - 1)
        assert worst < 0.05
        assert worst_body < 0.05


def test_the_arms_links_stand_where_the_kinematics_put_them(sim):
    scan(sim, 0.2)
    axes = sim.arm.axes_deg()
    for link, frame in enumerate(link_frames(sim.model, axes)):
        pose = sim.arm.link_pose(link)
        assert pose[:3, 3] * 1000 == pytest.approx(frame[:3, 3], abs=0.01)
        assert np.abs(pose[:3, :3] - frame[:3, :3]).max() < 1e-5
    assert np.allclose(link_frames(sim.model, axes)[-1], flange_pose(sim.model, axes))


def test_the_arm_follows_the_axes_with_the_gripper_on_its_flange(sim):
    start = CELL.skill.start
    axes = path_axes(sim, line((start.x, start.y), (start.x + 40, start.y + 200), 0.2))
    sim.reset(axes[0])
    drive(sim, axes)
    # At the interpolated setpoint, as the gantry (one step ahead would be 0.8 mm at 0.2 m/s).
    commanded = flange_pose(sim.model, axes[-1])[:3, 3]
    assert np.linalg.norm(sim.arm.link_pose(Arm.FLANGE)[:3, 3] * 1000 - commanded) < 0.05
    tool = sim._tool.copy()
    tool[:3, 3] /= 1000
    mount = sim.arm.link_pose(Arm.FLANGE) @ tool
    r, p = sim.gripper.tcp()
    assert np.linalg.norm(mount[:3, 3] - p) * 1000 < 0.1
    assert np.abs(mount[:3, :3] - r).max() < 1e-4


def test_the_arm_pushes_the_cable_only_where_it_strikes_it(sim):
    # The TCP passes 280 mm beyond the cable: the gripper clears it, the wrist sweeps through it.
    x, y = sim.cable_at(CELL.skill.start.z)
    before = sim.cable.polyline()
    axes = path_axes(sim, line((x + 280, y - 150), (x + 280, y + 150), 0.2))
    sim.reset(axes[0])
    drive(sim, axes)
    state = sim.grasp()
    assert state.arm_touched
    assert not state.palm_touched and not state.jaw_touched_before_grip
    assert sim.switches == []  # the rays see the cable only, and it never came in front
    assert np.linalg.norm(sim.cable.polyline() - before, axis=1).max() > 0.05


def test_a_cell_without_a_cable_gives_the_barriers_nothing_to_see(sim):
    with CellSim(CELL, seed=SEED, with_cable=False) as empty:
        assert empty.cable is None
        assert empty.fixture_mm == sim.fixture_mm  # the seed draws the same cell otherwise
        assert scan(empty, 0.2) == []
        assert all(light == 0.0 and covered == 0.0 for _, light, _, covered, _ in empty.trace)
        assert empty.cable_at(CELL.skill.start.z) is None
        empty.reset()
        empty.command_gripper(opening=False, closing=True)
        drive(empty, [empty.start_axes] * 20)
        state = empty.grasp()
        assert not state.held and not state.in_prism
        assert state.cable_xy_mm is None and state.cable_in_jaws_mm is None
        assert state.jaw_gap_mm < 1.0  # the jaws closed on nothing


def test_the_gui_falls_back_to_direct_without_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with CellSim(CELL, seed=SEED, gui=True) as s:
        assert s.gui is False
        assert s.client.getConnectionInfo()["connectionMethod"] == pb.DIRECT


def test_verify_keeps_pybullets_build_banner_out_of_its_output(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    krlgen = str(Path(sys.executable).parent / "krlgen")
    krc = tmp_path / "KRC"
    subprocess.run([krlgen, "build", SAMPLES / "cell.yaml", "-o", krc], check=True, timeout=60)
    result = subprocess.run(
        [krlgen, "verify", krc, "--seed", "1"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "pybullet build time" not in result.stderr + result.stdout
    assert result.stderr == ""
