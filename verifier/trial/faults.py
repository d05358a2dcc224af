"""Fault injection (`krlgen verify --fault NAME`, `--faults all`): the physical cell with a device
broken or a cable that is not what the program expects, and whether the program then does what
the skill's error handling demands.

Each fault changes the cell in one place, and `verify.trial` applies it there:

- the physical cell it is built from (`physical_cell`: a thicker cable, a displaced fixture),
  with or without a cable (`with_cable`);
- the devices (`CellSim.device_faults`): `valves` sees the valve outputs before the jaws do,
  `switchings` the barriers' switchings and `feedback` the reed switches before the
  controller's inputs do;
- the running trial (`attach`): an input forced once, or a tick hook of its own;
- the call (`call`): the velocities the caller passes to the skill.

A fault may be several at once (`Combined`): two devices failing together, when only that
reaches a branch of the program's error handling.

The parameters come from the cell file's `faults` section. Each fault names the result codes the
program may end with (`expected`, each with the method's error or the check of the program
that gives it); a fault the program may survive (a swinging cable, a late detection) names none,
and then the program is only required to say what the cell shows. A silent failure (RES_OK with
nothing held) or a runtime error of the program is never handled.
"""

from __future__ import annotations

import math
from typing import ClassVar

from krlgen.model.cell import FAULT_NAMES, Cell, Tolerance
from krlgen.model.diagnostics import Finding, InputError
from krlgen.model.frames import rotate


class Fault:
    """A fault of the physical cell; the base class changes nothing."""

    name = ""
    what = ""  # what it does to the cell, in one line
    # The results the skill must end with, each with the reason; empty: any the cell agrees with.
    expected: ClassVar[dict[str, str]] = {}
    with_cable = True
    robot_stays = False  # True: the program must end without moving the robot at all

    def physical_cell(self, cell: Cell) -> Cell:
        """The cell the physical cell is built from."""
        return cell

    def attach(self, controller, sim) -> None:
        """Once, after the cell is attached to the controller."""

    def valves(self, opening: bool, closing: bool) -> tuple[bool, bool]:
        """The valve outputs as the valves act on them."""
        return opening, closing

    def switchings(self, switches: list[tuple[str, float, bool]]) -> list[tuple[str, float, bool]]:
        """The barriers' switchings (barrier, time_s, detects) as the controller's inputs get them."""
        return switches

    def feedback(self, opened: bool, closed: bool) -> tuple[bool, bool]:
        """The gripper's reed switches (open, closed) as the controller's inputs get them."""
        return opened, closed

    def call(self, v_scan: float, v_feed: float) -> tuple[float, float]:
        """The velocities (m/s) the caller passes to the skill."""
        return v_scan, v_feed


class Combined(Fault):
    """Several faults at once; each hook passes through every part in turn."""

    def __init__(self, name: str, what: str, expected: dict[str, str], parts: tuple[Fault, ...]):
        self.name, self.what, self.expected, self.parts = name, what, expected, parts
        self.with_cable = all(p.with_cable for p in parts)
        self.robot_stays = any(p.robot_stays for p in parts)

    def physical_cell(self, cell):
        for part in self.parts:
            cell = part.physical_cell(cell)
        return cell

    def attach(self, controller, sim) -> None:
        for part in self.parts:
            part.attach(controller, sim)

    def valves(self, opening, closing):
        for part in self.parts:
            opening, closing = part.valves(opening, closing)
        return opening, closing

    def switchings(self, switches):
        for part in self.parts:
            switches = part.switchings(switches)
        return switches

    def feedback(self, opened, closed):
        for part in self.parts:
            opened, closed = part.feedback(opened, closed)
        return opened, closed

    def call(self, v_scan, v_feed):
        for part in self.parts:
            v_scan, v_feed = part.call(v_scan, v_feed)
        return v_scan, v_feed


class DeadBarrier(Fault):
    """The barrier's output never switches (cable cut, sensor dead)."""

    def __init__(self, barrier: str):
        self.barrier = barrier
        self.name = f"{barrier.lower()}_dead"
        self.what = f"{barrier}'s output never switches"
        if barrier == "B1":
            self.expected = {"RES_NOTHING": "nothing in range (error 1) after every rescan"}
        else:
            self.expected = {
                "RES_GRASP_FAILED": "nothing passed B2: grasp failed (error 3), retried"
            }

    def switchings(self, switches):
        return [s for s in switches if s[0] != self.barrier]


class StuckBarrier(Fault):
    """The barrier's output is on from the start and stays on (dirty lens, short circuit)."""

    def __init__(self, barrier: str):
        self.barrier = barrier
        self.name = f"{barrier.lower()}_stuck_on"
        self.what = f"{barrier}'s output is on from the start and never switches off"
        step = "scan" if barrier == "B1" else "feed"
        self.expected = {"RES_BLOCKED": f"{barrier} saw an object already when the {step} began"}

    def attach(self, controller, sim) -> None:
        io = sim.cell.io
        index, active = (
            (io.b1_in, io.b1_active) if self.barrier == "B1" else (io.b2_in, io.b2_active)
        )
        # A microsecond after the idle level the cell gave the input when it was attached.
        controller.set_input(index, active == "high", controller.time_s + 1e-6)

    def switchings(self, switches):
        return [s for s in switches if s[0] != self.barrier]


class LatchedBarrier(Fault):
    """The barrier's output switches on at the cable and then stays on (its output stage
    latches): the too-large guard of the scan (B1) or the feed (B2) must stop the motion."""

    def __init__(self, barrier: str):
        self.barrier = barrier
        self.name = f"{barrier.lower()}_latches_on"
        step = "scan" if barrier == "B1" else "feed"
        self.what = f"{barrier} switches on at the cable and never off again"
        self.expected = {
            "RES_TOO_LARGE": f"object too large (error 2): the guard stopped the {step}, no "
            "second edge"
        }

    def attach(self, controller, sim) -> None:
        self.latched = False

    def switchings(self, switches):
        out = []
        for barrier, time_s, detects in switches:
            if barrier == self.barrier and self.latched:
                continue
            out.append((barrier, time_s, detects))
            self.latched = self.latched or (barrier == self.barrier and detects)
        return out


class FlickeringB1(Fault):
    """B1 reports an object for a moment where there is none (a glint off the gallows, a loose
    contact): one pulse of PULSE_S at `at_s`, 5 ms after a cycle begins, so that the controller
    samples it exactly once. In the scan, before the cable, it is a pulse of one cycle's travel,
    shorter than any the cable gives."""

    name = "b1_flickers"
    expected: ClassVar = {
        "RES_OK": "the flicker is too short for the cable: ignored, the cable picked in one try"
    }
    PULSE_S = 0.010

    def __init__(self, at_s: float):
        self.at_s = at_s
        self.what = f"B1 flickers on for {self.PULSE_S * 1000:g} ms at {at_s:g} s"

    def attach(self, controller, sim) -> None:
        self.controller = controller
        self.done = False

    def switchings(self, switches):
        now = self.controller.time_s
        if self.done or now < self.at_s - 1e-9:
            return switches
        self.done = True
        start = now + 0.005
        return [*switches, ("B1", start, True), ("B1", start + self.PULSE_S, False)]


class FlickeringB2(Fault):
    """B2's emitter has a loose contact: the jolt of each start of a motion darkens it for
    PULSE_S, and B2 reports that as blocked. A feed stops on that pulse at once, a few mm from
    where it began, and its grasp closes on nothing, the cable untouched."""

    name = "b2_flickers"
    what = "B2 reports blocked for a moment whenever the gripper starts to move"
    PULSE_S = 0.03  # longer than two of the controller's 12 ms ticks: the program sees it

    def attach(self, controller, sim) -> None:
        self.controller = controller
        self.axes = tuple(controller.main_run.axes)
        self.moving = False
        self.blocked = False  # what B2 itself sees

    def switchings(self, switches):
        now = self.controller.time_s
        axes = tuple(self.controller.main_run.axes)
        moving = any(abs(a - b) > 1e-9 for a, b in zip(axes, self.axes))
        starts, self.moving, self.axes = moving and not self.moving, moving, axes
        for barrier, _, detects in switches:
            if barrier == "B2":
                self.blocked = detects
        if starts and not self.blocked:
            return [*switches, ("B2", now, True), ("B2", now + self.PULSE_S, False)]
        return switches


class StickingSpool(Fault):
    """The gripper valve's spool sticks in the close position at its `at_close`-th close
    (dirt, a worn seal): from then on the jaws stay closed, whatever the outputs say."""

    name = "spool_sticks"

    def __init__(self, at_close: int):
        self.at_close = at_close
        self.what = f"the valve's spool sticks closed at close {at_close}"

    def attach(self, controller, sim) -> None:
        self.closes, self.closing, self.stuck = 0, False, False

    def valves(self, opening, closing):
        if self.stuck:
            return False, True
        close = closing and not opening
        if close and not self.closing:
            self.closes += 1
            self.stuck = self.closes >= self.at_close
        self.closing = close
        return opening, closing


def shut_valve(name: str, cell: Cell) -> Combined:
    """B2 flickering, so that every grasp closes on nothing and is retried (error 3), and the
    valve's spool sticking closed: at the first close (the open before the retry fails), or at
    the last try's (the open after the last try fails)."""
    first = name == "valve_sticks_shut"
    at_close = 1 if first else cell.skill.retries + 1
    when = "before the retry" if first else "after the last try"
    what = (
        "B2 flickers as the gripper starts each motion, so every grasp closes on nothing; the "
        "valve's spool sticks closed at the "
        + ("first close" if first else f"last try's close (close {at_close})")
    )
    if cell.io.gripper_opened_in is None:
        what += " (the cell has no io.gripper_opened_in to see the jaws)"
        expected = {}
    else:
        expected = {"RES_GRIPPER_FAULT": f"the open feedback did not confirm the open {when}"}
    return Combined(name, what, expected, (FlickeringB2(), StickingSpool(at_close)))


class DeadOpenSwitch(Fault):
    """The reed switch that reports the jaws open never switches (its cable cut, the switch
    dead): the program sees the jaws not open after step 1."""

    name = "opened_switch_dead"

    def __init__(self, wired: bool):
        self.what = "the reed switch io.gripper_opened_in never reports the jaws open"
        if wired:
            self.expected = {
                "RES_GRIPPER_FAULT": "the open feedback did not confirm step 1: nothing moved"
            }
            self.robot_stays = True
        else:
            self.what += " (the cell has none: nothing to see)"

    def feedback(self, opened, closed):
        return False, closed


class SlowGripper(Fault):
    """The jaws move `factor` times slower than the cell's closing_time (a flow-control valve
    turned down, low air pressure): the closed switch comes after GRIP_TIME. The jaws are slow,
    not faulty, and still close on the cable."""

    name = "gripper_slow"
    expected: ClassVar = {"RES_OK": "the jaws are slow, not faulty: the program waited for them"}

    def __init__(self, factor: float):
        self.factor = factor
        self.what = f"the jaws take {factor:g} times their closing time"

    def physical_cell(self, cell):
        slow = cell.gripper.closing_time * self.factor
        return cell.model_copy(
            update={"gripper": cell.gripper.model_copy(update={"closing_time": slow})}
        )


class StuckValve(Fault):
    """The valves do not move the jaws (no air, a stuck spool): they stay open, as at the start."""

    name = "valve_stuck"
    what = "the gripper's valves do not switch: the jaws stay open"
    expected: ClassVar = {"RES_GRIPPER_FAULT": "the closed feedback did not confirm the jaws"}

    def valves(self, opening, closing):
        return False, False  # neither valve on: the jaws stay where they are


class NoCable(Fault):
    """Nothing hangs at the gallows (the last cable was taken, the feeder is empty)."""

    name = "no_cable"
    what = "no cable hangs at the gallows"
    expected: ClassVar = {"RES_NOTHING": "nothing in range (error 1) after every rescan"}
    with_cable = False


class ThickCable(Fault):
    """Another cable form, thicker than the jaws open."""

    name = "cable_too_thick"
    expected: ClassVar = {
        "RES_TOO_LARGE": "object too large (error 2): no second edge within DS_MAX"
    }

    def __init__(self, diameter_mm: float):
        self.diameter_mm = diameter_mm
        self.what = f"the cable is {diameter_mm:g} mm thick, more than the jaws open"

    def physical_cell(self, cell):
        return cell.model_copy(
            update={
                "cable": cell.cable.model_copy(update={"diameter": self.diameter_mm, "wires": 1})
            }
        )


class CableAtScanEnd(Fault):
    """The fixture hangs along the gallows (eta) where B1's line of sight ends the scan: B1
    switches on as the scan stops, its second edge beyond the scan's end. The fault puts the
    fixture there exactly (its tolerance does not apply). The skill measures it again past the
    end (SCAN_END) and picks it up."""

    name = "cable_at_scan_end"
    expected: ClassVar = {
        "RES_OK": "the scan ended while B1 still saw the cable: measured again past the end"
    }

    def __init__(self, cell: Cell):
        b1, skill, f = cell.barriers.b1, cell.skill, cell.gallows.fixture
        eta, xi = cell.eta, cell.xi
        a = math.radians(
            b1.alpha
        )  # B1's line of sight: xi turned by alpha (verifier.cell.ideal_cell)
        sight = (
            math.cos(a) * xi[0] - math.sin(a) * xi[1],
            math.sin(a) * xi[0] + math.cos(a) * xi[1],
        )
        start, fixture = (skill.start.x, skill.start.y), (f.x, f.y)
        lens_eta = _dot(start, eta) + b1.offset.eta + skill.max_scan_length
        ahead = (_dot(fixture, xi) - _dot(start, xi) - b1.offset.xi) / _dot(sight, xi)
        self.eta_mm = lens_eta + ahead * _dot(sight, eta) - _dot(fixture, eta)
        self.what = f"the fixture hangs {self.eta_mm:+.0f} mm along eta, where the scan ends"

    def physical_cell(self, cell):
        eta, f = cell.eta, cell.gallows.fixture
        moved = f.model_copy(
            update={"x": f.x + self.eta_mm * eta[0], "y": f.y + self.eta_mm * eta[1]}
        )
        gallows = cell.gallows.model_copy(
            update={"fixture": moved, "fixture_tolerance": Tolerance()}
        )
        return cell.model_copy(update={"gallows": gallows})


def _dot(a, b) -> float:
    return sum(x * y for x, y in zip(a, b))


class DisplacedFixture(Fault):
    """The gallows' fixture hangs elsewhere than the cell file says, beyond its tolerance."""

    name = "fixture_displaced"
    expected: ClassVar = {
        "RES_OK": "found where it hangs now, with the rescans of error 1 if needed",
        "RES_NOTHING": "out of the rescans' reach: nothing in range (error 1)",
    }

    def __init__(self, eta_mm: float, xi_mm: float, z_mm: float):
        self.offset = (eta_mm, xi_mm, z_mm)
        parts = [f"{v:+g} mm along {k}" for k, v in zip(("eta", "xi", "z"), self.offset) if v]
        self.what = f"the fixture hangs {', '.join(parts)} from its place, beyond its tolerance"

    def physical_cell(self, cell):
        eta, xi, z = self.offset
        f = cell.gallows.fixture
        moved = f.model_copy(
            update={
                "x": f.x + eta * cell.eta[0] + xi * cell.xi[0],
                "y": f.y + eta * cell.eta[1] + xi * cell.xi[1],
                "z": f.z + z,
            }
        )
        return cell.model_copy(
            update={"gallows": cell.gallows.model_copy(update={"fixture": moved})}
        )


class DelayedDetection(Fault):
    """The controller detects the barriers' edges whole ticks late (interrupt detection busy)."""

    name = "detection_delayed"

    def __init__(self, ticks: int):
        self.ticks = ticks
        self.delay_s = 0.0
        self.what = f"the barriers' edges reach the controller {ticks} ticks late"

    def attach(self, controller, sim) -> None:
        self.delay_s = self.ticks * controller.tick_s

    def switchings(self, switches):
        return [(barrier, t + self.delay_s, detects) for barrier, t, detects in switches]


class SwingingCable(Fault):
    """A push sets the cable swinging about its fixture in its first mode, that of a hanging
    chain (gravity holds the cable far more than its bending stiffness): each link gets the
    impulse of that mode's velocity, scaled to a swing of `amplitude_mm` at the grasp height. The
    mode shape is J0(2.405 sqrt(h / L)), h the height above the free end, ω = 1.2025 sqrt(g / L).
    The simulated cable, with its plastic bend and its joints' dampers, swings about 4/5 of it."""

    name = "cable_swings"

    def __init__(self, amplitude_mm: float, direction: str, at_s: float):
        self.amplitude_mm = amplitude_mm
        self.direction = direction
        self.at_s = at_s
        self.what = f"the cable swings along {direction}, about {amplitude_mm:g} mm at the grasp"
        self.pushed = False

    def attach(self, controller, sim) -> None:
        if sim.cable is None:
            return
        self.pushed = False
        controller.tick_hooks.append(lambda c: self._push(c, sim))

    def _push(self, controller, sim) -> None:
        from verifier.cell.bullet import pb
        from verifier.cell.cable import GRAVITY_M_S2

        if self.pushed or controller.time_s < self.at_s - 1e-9:
            return
        self.pushed = True
        sim.push_cable()
        cell, cable = sim.cell, sim.cable
        along = cell.eta if self.direction == "eta" else cell.xi
        push = rotate(cell.robot.base.frame.rotation, along)  # the base stands vertical
        length = cell.cable.length / 1000
        top = cable.shape.fixture_m[2]  # world, like the links
        grasp = (sim.fixture_mm[2] - cell.skill.start.z) / 1000  # below the fixture

        def mode(below_m: float) -> float:
            return _bessel_j0(2.405 * math.sqrt(max(0.0, length - below_m) / length))

        speed = self.amplitude_mm / 1000 * 1.2025 * math.sqrt(GRAVITY_M_S2 / length) / mode(grasp)
        turn = (push[1], -push[0], 0.0)  # push x up: a link whose lower end moves faster
        states = sim.client.getLinkStates(cable.body, cable.joints)
        dt = sim.physics.dt_s
        seg = cable.segment_m
        for link, state in zip(cable.joints, states):
            centre = state[0]
            below = top - centre[2]
            inertia = sim.client.getDynamicsInfo(cable.body, link)[2][0]
            # Each link's momentum and spin in the mode, given over the next physics step only
            # (PyBullet clears external forces after it). The links' raised rotational inertia
            # (verifier.cell.cable) would take up much of a push without the spin.
            force = cable.segment_mass * speed * mode(below) / dt
            spin = speed * (mode(below + seg / 2) - mode(below - seg / 2)) / seg
            sim.client.applyExternalForce(
                cable.body, link, [force * c for c in push], list(centre), pb.WORLD_FRAME
            )
            sim.client.applyExternalTorque(
                cable.body, link, [inertia * spin / dt * c for c in turn], pb.WORLD_FRAME
            )


class BadVelocity(Fault):
    """The caller passes a scan velocity the skill must refuse (more than V_PATH_MAX, or not
    positive): an operator's typo, m/s for mm/s."""

    name = "bad_velocity"
    expected: ClassVar = {
        "RES_BAD_PARAM": "V_S not in 0 < v <= V_PATH_MAX: refused before anything moved"
    }
    robot_stays = True

    def __init__(self, v_scan: float):
        self.v_scan = v_scan
        self.what = f"the caller passes V_S = {v_scan:g} m/s"

    def call(self, v_scan, v_feed):
        return self.v_scan, v_feed


def _bessel_j0(x: float) -> float:
    """The Bessel function J0 by its series (|x| <= 3 here)."""
    term, total = 1.0, 1.0
    for k in range(1, 20):
        term *= -(x * x / 4) / (k * k)
        total += term
    return total


class OperatorStop(Fault):
    """The operator stops the program for `duration_s` (the STOP key, or the enabling switch let
    go) one tick after a moment of the skill: B1's first edge (between its two edges), B2's first
    edge (in the feed), or the close valve switching on (while the jaws close)."""

    MOMENTS: ClassVar = {
        "operator_stop_scan": "between B1's two edges",
        "operator_stop_feed": "in the feed, after B2's first edge",
        "operator_stop_close": "while the jaws close",
    }
    expected: ClassVar = {"RES_OK": "an operator stop must not change what the skill does"}

    def __init__(self, name: str, cell: Cell, duration_s: float = 1.0):
        self.name = name
        self.duration_s = duration_s
        self.what = f"the operator stops the program for {duration_s:g} s {self.MOMENTS[name]}"
        ir, io = cell.skill.interrupts, cell.io
        self._moment = {
            "operator_stop_scan": ("interrupt", "number", ir.b1_begin),
            "operator_stop_feed": ("interrupt", "number", ir.b2_begin),
            "operator_stop_close": ("output", "index", io.gripper_close_out),
        }[name]
        self._seen = 0
        self._done = False

    def attach(self, controller, sim) -> None:
        controller.tick_hooks.append(self._watch)

    def _watch(self, controller) -> None:
        if self._done:
            return
        kind, key, value = self._moment
        events = controller.events
        for event in events[self._seen :]:
            if event["kind"] == kind and event.get(key) == value and event.get("value", True):
                start = controller.time_s + controller.tick_s
                controller.operator_stops = (
                    *controller.operator_stops,
                    (start, start + self.duration_s),
                )
                self._done = True
                break
        self._seen = len(events)


def fault_named(name: str, cell: Cell) -> Fault:
    """The fault `name` (snake or kebab case) with its parameters from the cell's `faults`."""
    key = name.strip().lower().replace("-", "_")
    f = cell.faults
    if key == "b1_dead":
        return DeadBarrier("B1")
    if key == "b1_flickers":
        return FlickeringB1(f.b1_flickers.at)
    if key == "b2_dead":
        return DeadBarrier("B2")
    if key == "b1_stuck_on":
        return StuckBarrier("B1")
    if key == "b1_latches_on":
        return LatchedBarrier("B1")
    if key == "b2_latches_on":
        return LatchedBarrier("B2")
    if key == "b2_stuck_on":
        return StuckBarrier("B2")
    if key == "valve_stuck":
        return StuckValve()
    if key == "gripper_slow":
        return SlowGripper(f.gripper_slow.factor)
    if key in ("valve_sticks_shut", "valve_sticks_late"):
        return shut_valve(key, cell)
    if key == "opened_switch_dead":
        return DeadOpenSwitch(cell.io.gripper_opened_in is not None)
    if key == "no_cable":
        return NoCable()
    if key == "cable_too_thick":
        return ThickCable(cell.thick_cable)
    if key == "cable_at_scan_end":
        return CableAtScanEnd(cell)
    if key == "fixture_displaced":
        d = f.fixture_displaced
        return DisplacedFixture(d.eta, d.xi, d.z)
    if key == "detection_delayed":
        return DelayedDetection(f.detection_delayed.ticks)
    if key == "cable_swings":
        s = f.cable_swings
        return SwingingCable(s.amplitude, s.direction, s.at)
    if key == "bad_velocity":
        return BadVelocity(f.bad_velocity.v_scan)
    if key in OperatorStop.MOMENTS:
        return OperatorStop(key, cell)
    raise InputError(
        [Finding("--fault", 1, 1, f"{name!r} is no fault; the faults are {', '.join(FAULT_NAMES)}")]
    )


def faults_for(cell: Cell, names) -> tuple[Fault, ...]:
    """The faults named (the cell's `faults.active` when `names` is None)."""
    names = cell.faults.active if names is None else names
    return tuple(fault_named(n, cell) for n in names)
