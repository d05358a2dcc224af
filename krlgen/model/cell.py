"""The cell file: what a robot programmer writes about the cell, validated into a typed `Cell`.

Sections: robot, io, gripper, barriers, skill, gallows, cable, and the verifier's simulation and
faults (the faults `krlgen verify` injects, verifier.trial.faults). Each quantity has one unit (mm,
deg, m/s, s ...; see `krlgen.model.units`) and may be written with it (`20 mm`). Validation happens in two
layers: pydantic checks each key on its own (type, range, unknown and missing keys), then
`consistency_problems` checks what only the keys together can say (B1's range against d_max, the
start pose against the robot's reach, interrupt numbers against the controller). Every finding
names the file, the line and the key path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError

from krlgen.model.controllers import OPERATING_MODES, PROFILES, STANDARD_MODULES
from krlgen.model.diagnostics import Finding, InputError
from krlgen.model.frames import Frame, rotate
from krlgen.model.literals import (
    SYSTEM_TYPES,
    check_krl_text,
    krl_name_problem,
)
from krlgen.model.robot import MODELS, reach_problem, wrist_point
from krlgen.model.units import (
    ACCELERATION,
    ANGLE,
    ANGULAR_SPEED,
    BENDING_STIFFNESS,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    LINEAR_DENSITY,
    SPEED,
    TIME,
    quantity,
)
from krlgen.model.yaml_source import line_of, load_yaml_file

Mm = quantity(LENGTH, ge=-10000, le=10000)
Deg = quantity(ANGLE, ge=-360, le=360)
Count = Annotated[int, Field(ge=0, le=20)]


# The controllers and profiles a cell may name: those of the controller table.
CONTROLLERS = tuple(p.controller for p in PROFILES.values())
PROFILE_NAMES = tuple(PROFILES)


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class FrameSpec(Section):
    """A KRL FRAME: x, y, z in mm; a, b, c in degrees (KUKA's Z, Y', X'' angles)."""

    x: Mm
    y: Mm
    z: Mm
    a: Deg = 0.0
    b: Deg = 0.0
    c: Deg = 0.0

    @property
    def frame(self) -> Frame:
        return Frame(self.x, self.y, self.z, self.a, self.b, self.c)


class Point(Section):
    x: Mm
    y: Mm
    z: Mm


class Tolerance(Section):
    x: quantity(LENGTH, ge=0, le=500) = 0.0
    y: quantity(LENGTH, ge=0, le=500) = 0.0
    z: quantity(LENGTH, ge=0, le=500) = 0.0


class Robot(Section):
    model: Literal["KR 15"] = "KR 15"
    controller: Literal[CONTROLLERS] = "KR C1"  # type: ignore[valid-type]
    kss_profile: Literal[PROFILE_NAMES] = "krc1"  # type: ignore[valid-type]
    base: FrameSpec
    tool: FrameSpec


# Each key on its own may name any I/O, interrupt or timer some profile has; whether this cell's
# profile has it is a consistency check (consistency_problems).
IoNumber = Annotated[
    int, Field(ge=1, le=max(max(p.wired_inputs, p.outputs) for p in PROFILES.values()))
]


class Io(Section):
    gripper_open_out: IoNumber
    gripper_close_out: IoNumber
    gripper_opened_in: IoNumber | None = None
    gripper_closed_in: IoNumber | None = None
    b1_in: IoNumber
    b2_in: IoNumber
    b1_active: Literal["high", "low"] = "high"
    b2_active: Literal["high", "low"] = "high"


class Gripper(Section):
    aperture: quantity(LENGTH, gt=0, le=200) = 20.0
    jaw_shape: Literal["prism", "flat"] = "prism"
    jaw_depth: quantity(LENGTH, gt=0, le=200) = 40.0
    closing_time: quantity(TIME, gt=0, le=10) = 0.15
    force_limit: quantity(FORCE, gt=0, le=2000) = 20.0
    # How much longer than closing_time the program waits for a feedback switch before it calls
    # the gripper faulty (None: closing_time again, see Cell.feedback_wait).
    feedback_wait: quantity(TIME, ge=0, le=10) = None


class Offset(Section):
    """A place relative to the TCP, in the directions of the skill (at the start orientation);
    each of the three is required: a lens mounted exactly at the TCP is worth saying."""

    eta: Mm
    xi: Mm
    z: Mm


class ReflexBarrier(Section):
    offset: Offset
    alpha: quantity(ANGLE, gt=-45, lt=45) = 0.0
    range_min: quantity(LENGTH, ge=0, le=5000) = 15.0
    range_max: quantity(LENGTH, gt=0, le=5000) = 100.0
    response_time: quantity(TIME, gt=0, le=1) = 0.015
    # An infrared LED's spot grows to several mm; a laser diode's stays about a millimetre
    # (the simulation's spot defaults follow it, docs/cell-file.md).
    light: Literal["infrared", "laser"] = "infrared"


class OneWayBarrier(Section):
    offset_xi: Mm = 0.0
    response_time: quantity(TIME, gt=0, le=1) = 0.001


class Barriers(Section):
    b1: ReflexBarrier
    b2: OneWayBarrier = OneWayBarrier()


InterruptNumber = Annotated[
    int,
    Field(
        ge=min(p.interrupt_numbers.start for p in PROFILES.values()),
        le=max(p.interrupt_numbers.stop - 1 for p in PROFILES.values()),
    ),
]


class Interrupts(Section):
    b1_begin: InterruptNumber = 21
    b1_end: InterruptNumber = 22
    b2_begin: InterruptNumber = 23
    b2_end: InterruptNumber = 24
    too_large: InterruptNumber = 25


Direction = Annotated[list[float], Field(min_length=3, max_length=3)]


class Skill(Section):
    name: str = "PICK_DLO"
    comment: str = "Pick up a hanging cable form"
    start: FrameSpec
    scan_direction: Direction
    feed_direction: Direction
    v_scan: quantity(SPEED, gt=0) = 0.2
    v_feed: quantity(SPEED, gt=0) = 0.1
    v_move: quantity(SPEED, gt=0) = 0.25
    acc_path: quantity(ACCELERATION, gt=0, le=10) = 2.0
    vel_ori: quantity(ANGULAR_SPEED, gt=0, le=500) = 90.0
    max_scan_length: quantity(LENGTH, gt=0, le=3000) = 300.0
    d_max: quantity(LENGTH, gt=0, le=5000) = None  # None: the safe step (see Cell.d_max)
    delta_s_max: quantity(LENGTH, gt=0, le=200) = 15.0  # docs/cell-file.md: why 15 mm
    rescans: Count = 2
    retries: Count = 2
    retry_feed_scale: quantity(DIMENSIONLESS, gt=0, lt=1) = 0.5
    max_feed_length: quantity(LENGTH, gt=0, le=3000) = 150.0
    latency_compensation: bool = False
    # After a scan at v_scan that saw nothing, scan the same line again at the confirming
    # velocity before stepping d_max closer (issue 13): false is the paper's skill.
    recheck_empty_scan: bool = True
    guard_timer: Annotated[int, Field(ge=1, le=max(p.timers for p in PROFILES.values()))] = 1
    # None: each barrier's own, its response time and the KR C1's 14 ms detection uncertainty
    # (Cell.guard_margin).
    guard_margin: quantity(TIME, ge=0, le=1) = None
    interrupts: Interrupts = Interrupts()


class Gallows(Section):
    fixture: Point
    fixture_tolerance: Tolerance = Tolerance()


class Cable(Section):
    form: str
    length: quantity(LENGTH, gt=0, le=5000)
    diameter: quantity(LENGTH, gt=0, le=200)
    mass_per_length: quantity(LINEAR_DENSITY, gt=0, le=20)
    surface: Literal["black_tape", "white_pvc", "coloured_bundle"]
    rest_bend: quantity(ANGLE, ge=0, le=180) = 40.0
    bend_uncertainty: quantity(ANGLE, ge=0, le=90) = 15.0
    bending_stiffness: quantity(BENDING_STIFFNESS, gt=0, le=100) = 0.02
    # A bundle of single wires (form C): side by side on a ring filling the diameter, with the
    # gaps that leaves, sheaths of different colours. 1: one round surface (forms A, A w).
    wires: Annotated[int, Field(ge=1, le=19)] = 1
    wire_diameter: quantity(LENGTH, gt=0, le=100) = None


Share = quantity(DIMENSIONLESS, ge=0, le=1)

# B1's light spot at the lens and at range_max (mm) by its light source, where the cell file gives
# none: an infrared LED behind a small lens, a laser diode's collimated beam.
B1_SPOTS = {"infrared": (3.0, 12.0), "laser": (0.5, 1.0)}


class ReflexModel(Section):
    """How the simulated B1 turns the light its cable sends back into a switching output
    (verifier only; docs/cell-file.md says where each value comes from)."""

    remission_black_tape: quantity(DIMENSIONLESS, gt=0, le=1) = 0.35
    remission_coloured_bundle: Share = 0.8
    remission_white_pvc: Share = 0.88
    remission_spread: Share = 0.05
    colour_spread: Share = 0.15  # a bundle's wires: remission within +-this share of the surface's
    # The defaults are an infrared LED's; where barriers.b1.light is laser and the cell file
    # gives no spot, the verifier takes a laser diode's (B1_SPOTS, docs/cell-file.md).
    spot_diameter_lens: quantity(LENGTH, gt=0, le=50) = B1_SPOTS["infrared"][0]
    spot_diameter_far: quantity(LENGTH, gt=0, le=100) = B1_SPOTS["infrared"][1]
    # B1's excess gain at maximum sensitivity on black textile tape filling the spot at
    # range_max: what E1 pins (docs/experiments.md). With the tape's remission it gives the
    # white card's, and so the light of every other surface.
    gain_black_tape: quantity(DIMENSIONLESS, gt=0, le=20) = 1.0
    sensitivity: Literal["taught"] | quantity(DIMENSIONLESS, gt=0, le=1) = "taught"
    teach_reserve: quantity(DIMENSIONLESS, ge=1, le=20) = 2.0
    hysteresis: quantity(DIMENSIONLESS, ge=0, lt=1) = 0.15
    pulses: Annotated[int, Field(ge=1, le=20)] = 3
    # Not given in the cell file: a twentieth of B1's response time (0.75 ms for the sample's
    # 15 ms), calibrated on E1 (docs/experiments.md).
    pulse_period: quantity(TIME, gt=0, le=0.05) = 0.00075
    noise: quantity(DIMENSIONLESS, ge=0, le=1) = 0.05


class OneWayModel(Section):
    """How the simulated B2's beam decides it is blocked (verifier only)."""

    beam_diameter: quantity(LENGTH, gt=0, le=20) = 1.6
    rays: Annotated[int, Field(ge=1, le=25)] = 5
    blocked_share_on: quantity(DIMENSIONLESS, gt=0, le=1) = 0.5
    blocked_share_off: quantity(DIMENSIONLESS, ge=0, le=1) = 0.3


# The simulation parameters no data sheet gives, each with a plausible range (low, high) in the
# key's own unit; `krlgen verify --model-uncertainty` draws them per trial. Where each range comes
# from is in docs/cell-file.md (`simulation.uncertainty`).
MODEL_UNCERTAINTY: dict[str, tuple[float, float]] = {
    "b1.spot_diameter_far": (6.0, 20.0),  # mm at range_max: miniature IR diffuse sensors
    "b1.remission_black_tape": (0.2, 0.5),  # dark in the infrared: the paper's "strongly"
    "b1.gain_black_tape": (0.93, 1.06),  # where E1 still holds (docs/experiments.md)
    "b1.remission_white_pvc": (0.8, 0.92),
    "b1.remission_coloured_bundle": (0.7, 0.88),  # between black (worst) and white
    "b1.colour_spread": (0.05, 0.3),
    "b1.noise": (0.02, 0.1),
    "b1.hysteresis": (0.05, 0.25),
    "b1.pulse_period": (0.0005, 0.001),  # s; where E1 still holds (docs/experiments.md)
    "input_delay": (0.001, 0.005),  # s
    "jaw_friction": (0.6, 1.5),  # the capture range E1 pins least
}


class Simulation(Section):
    """The physical cell's model parameters that no data sheet gives (verifier only)."""

    b1: ReflexModel = ReflexModel()
    b2: OneWayModel = OneWayModel()
    input_delay: quantity(TIME, ge=0, le=0.05) = PROFILES["krc1"].input_filter_s
    jaw_friction: quantity(DIMENSIONLESS, gt=0, le=5) = 1.2
    cable_links: Annotated[int, Field(ge=4, le=30)] = 20
    uncertainty: dict[str, Annotated[list[float], Field(min_length=2, max_length=2)]] = Field(
        default_factory=lambda: {k: list(v) for k, v in MODEL_UNCERTAINTY.items()}
    )


# The faults `krlgen verify --fault NAME` injects into the physical cell (verifier.trial.faults).
# The KR C1's interrupt detection uncertainty (the paper): an input change reaches an interrupt
# up to this late.
DETECTION_UNCERTAINTY_S = 0.014

# How far before B1's first edge the confirming pass of the too-large check ends (mm): beyond
# the first edge's delay and the light spot's half width at any speed the cell allows.
CONFIRM_RUN_MM = 20.0

FAULT_NAMES = (
    "b1_dead",
    "b1_stuck_on",
    "b1_latches_on",
    "b1_flickers",
    "b2_dead",
    "b2_stuck_on",
    "b2_latches_on",
    "valve_stuck",
    "valve_sticks_shut",
    "valve_sticks_late",
    "gripper_slow",
    "opened_switch_dead",
    "no_cable",
    "cable_too_thick",
    "cable_at_scan_end",
    "fixture_displaced",
    "detection_delayed",
    "cable_swings",
    "bad_velocity",
    "operator_stop_scan",
    "operator_stop_feed",
    "operator_stop_close",
)
FaultName = Literal[FAULT_NAMES]


class FlickerFault(Section):
    # When B1 flickers (s after the skill's call): in the sample cell's first scan, before
    # the cable.
    at: quantity(TIME, ge=0, le=3600) = 0.5


class SlowGripperFault(Section):
    # How many times its closing_time the jaws take: a flow-control valve turned down after
    # maintenance (no data sheet; 4 puts the closed switch, 3 mm into the 10 mm stroke, past
    # closing_time).
    factor: quantity(DIMENSIONLESS, ge=1, le=10) = 4.0


class ThickCableFault(Section):
    diameter: quantity(LENGTH, gt=0, le=200) = None  # None: 1.5 x the aperture (Cell.thick_cable)


class DisplacedFixtureFault(Section):
    """Where the fixture really hangs against gallows.fixture, along the skill's directions."""

    eta: Mm = 0.0
    xi: Mm = 60.0
    z: Mm = 0.0


class DelayedDetectionFault(Section):
    ticks: Annotated[int, Field(ge=1, le=50)] = 3


class SwingingCableFault(Section):
    amplitude: quantity(LENGTH, gt=0, le=200) = 10.0  # at the grasp height (the start's z)
    direction: Literal["eta", "xi"] = "eta"
    at: quantity(TIME, ge=0, le=60) = 0.0  # after the skill's call


class BadVelocityFault(Section):
    v_scan: quantity(SPEED, ge=-100, le=100) = 3.0  # the caller's V_S, not in 0 < v <= V_PATH_MAX


class OperatorStop(Section):
    """The operator stops the program (the STOP key, or lets go of the enabling switch) and
    starts it again."""

    at: quantity(TIME, ge=0, le=600)  # after the skill's call
    duration: quantity(TIME, gt=0, le=600) = 1.0  # until the operator starts again


class Operation(Section):
    """How the controller runs the program (verifier only): the operating mode, the program
    override the operator set, and operator stops."""

    mode: Literal[OPERATING_MODES] = "AUT"  # type: ignore[valid-type]
    override: Annotated[int, Field(ge=0, le=100)] = 100  # $OV_PRO, %
    stops: list[OperatorStop] = Field(default_factory=list)


# The thinnest cable form a build accepts (mm): below it the diameter is a unit slip.
CABLE_DIAMETER_MIN_MM = 1.0

# The default work window's margin around the region the skill moves in (Cell.window_box).
WINDOW_MARGIN_MM = 50.0


def _ordered(pair: list) -> list:
    if pair[0] > pair[1]:
        raise ValueError(f"must be [low, high]: {pair[0]:g} is above {pair[1]:g}")
    return pair


def _range(kind, **limits):
    """A [low, high] pair of quantities of `kind` (units as every key's), low <= high."""
    return Annotated[
        list[quantity(kind, **limits)], Field(min_length=2, max_length=2), AfterValidator(_ordered)
    ]


# A [low, high] pair of override percentages, 1..100.
_Percentages = Annotated[
    list[Annotated[int, Field(ge=1, le=100)]],
    Field(min_length=2, max_length=2),
    AfterValidator(_ordered),
]


class WorkWindow(Section):
    """The box in $BASE the TCP must stay inside (the safety property work_window of `krlgen
    verify` and `krlgen falsify`): each axis as [low, high] in mm."""

    x: _range(LENGTH, ge=-10000, le=10000)
    y: _range(LENGTH, ge=-10000, le=10000)
    z: _range(LENGTH, ge=-10000, le=10000)


class EnvelopeObject(Section):
    """Something other than the cable form that may hang at the fixture (another cable form, a
    bundle thicker than the aperture): its diameter range and its surface."""

    name: str = "another object"
    diameter: _range(LENGTH, gt=0, le=200)
    surface: Literal["black_tape", "white_pvc", "coloured_bundle"] = "black_tape"


class StartTolerance(Section):
    """How far the robot may stand from the taught start pose when the skill is called (+/-)."""

    x: quantity(LENGTH, ge=0, le=500) = 0.0
    y: quantity(LENGTH, ge=0, le=500) = 0.0
    z: quantity(LENGTH, ge=0, le=500) = 0.0
    a: quantity(ANGLE, ge=0, le=45) = 0.0


AUTOMATIC_MODES = ("T1", "T2", "AUT")  # EX is driven by a host, not by an operator's pendant


class OperatorEnvelope(Section):
    """What the operator may do while the skill runs: the modes, the override at the start and
    its changes (the override keys, at any moment), stops and starts (the STOP key, the enabling
    switch let go)."""

    modes: Annotated[list[Literal[AUTOMATIC_MODES]], Field(min_length=1)] = list(  # type: ignore[valid-type]
        AUTOMATIC_MODES
    )
    override: _Percentages = [1, 100]
    override_changes: Annotated[int, Field(ge=0, le=5)] = 1
    # What a change may set (default: the override's range): a commissioning at 10..30 % whose
    # operator may turn it up to 100 % at any moment.
    change_to: _Percentages | None = None
    stops: Annotated[int, Field(ge=0, le=5)] = 1
    stop_duration: _range(TIME, gt=0, le=60) = [0.2, 2.0]


class Envelope(Section):
    """What may differ in the real cell from the nominal one, for `krlgen falsify` (the plug's
    window is gallows.fixture_tolerance). Every key optional; the defaults follow from the cell
    (Cell.envelope_* properties)."""

    cable_diameter: _range(LENGTH, gt=0, le=200) = None  # default: [diameter, diameter]
    bend: _range(ANGLE, ge=0, le=180) = None  # default: rest_bend +/- bend_uncertainty
    objects: list[EnvelopeObject] = Field(default_factory=list)
    start_tolerance: StartTolerance = StartTolerance()
    v_scan: _range(SPEED, gt=0, le=100) = None  # the calls' V_S; default up to V_PATH_MAX
    v_feed: _range(SPEED, gt=0, le=100) = None  # the calls' V_F; default up to V_FEED_MAX
    operator: OperatorEnvelope = OperatorEnvelope()


class Faults(Section):
    """The faults a plain `krlgen verify` injects, and the parameters of each (verifier only)."""

    active: list[FaultName] = []
    cable_too_thick: ThickCableFault = ThickCableFault()
    fixture_displaced: DisplacedFixtureFault = DisplacedFixtureFault()
    detection_delayed: DelayedDetectionFault = DelayedDetectionFault()
    cable_swings: SwingingCableFault = SwingingCableFault()
    bad_velocity: BadVelocityFault = BadVelocityFault()
    gripper_slow: SlowGripperFault = SlowGripperFault()
    b1_flickers: FlickerFault = FlickerFault()


class Cell(Section):
    """A whole cell file."""

    robot: Robot
    io: Io
    gripper: Gripper = Gripper()
    barriers: Barriers
    skill: Skill
    gallows: Gallows
    cable: Cable
    simulation: Simulation = Simulation()
    operation: Operation = Operation()
    faults: Faults = Faults()
    work_window: WorkWindow | None = None  # default: Cell.window_box
    envelope: Envelope = Envelope()

    @property
    def d_max(self) -> float:
        """The step towards the gallows before a rescan (mm): by default the longest that is
        safe (`safe_rescan_step`), at most B1's whole range."""
        if self.skill.d_max is not None:
            return self.skill.d_max
        b1 = self.barriers.b1
        return max(0.0, min(b1.range_max - b1.range_min, self.safe_rescan_step))

    def guard_margin(self, barrier: str) -> float:
        """How long the too-large guard waits beyond DS_MAX and the latch at v for the second
        edge (s): the edge reaches the program up to the barrier's response time and the
        controller's detection uncertainty late (unless skill.guard_margin says otherwise)."""
        if self.skill.guard_margin is not None:
            return self.skill.guard_margin
        b = self.barriers.b1 if barrier == "B1" else self.barriers.b2
        return b.response_time + DETECTION_UNCERTAINTY_S

    @property
    def feedback_wait(self) -> float:
        """How long after closing_time the program still waits for a gripper's feedback switch
        (s): by default one more closing time, for jaws slowed by low air pressure."""
        wait = self.gripper.feedback_wait
        return self.gripper.closing_time if wait is None else wait

    @property
    def end_run(self) -> float:
        """How far past its first edge the program measures an object that the scan's end cut
        off (mm): DS_MAX and the confirming pass's run, so that the guard decides before it."""
        return self.skill.delta_s_max + CONFIRM_RUN_MM

    @property
    def palm_distance(self) -> float:
        """From B2's beam back to the palm along the feed (mm): the jaws reach jaw_depth / 2
        each side of the TCP, the beam crosses them offset_xi ahead of it."""
        return self.gripper.jaw_depth / 2 + self.barriers.b2.offset_xi

    @property
    def v_feed_max(self) -> float:
        """The fastest feed (m/s) that stops the cable short of the palm (0: none does).

        The method's error 3: a feed too fast pushes the cable into the gripper body before the
        motion stops. When B2's beam clears again the cable's leading side stands about its
        diameter past the beam; the stop comes B2's response time and the KR C1's detection
        uncertainty later, and BRAKE F then needs v^2 / (2 a). Its deceleration is not in any
        data sheet we have: at least the path's own acc_path is assumed (the verifier's model
        brakes twice as hard), so the bound is on the safe side. Solved for v:
        room = v * late + v^2 / (2 a), to the mm/s below."""
        room = (self.palm_distance - self.cable.diameter) / 1000  # m
        if room <= 0:
            return 0.0
        late = self.barriers.b2.response_time + DETECTION_UNCERTAINTY_S
        a = self.skill.acc_path
        return math.floor(a * (math.sqrt(late * late + 2 * room / a) - late) * 1000 + 1e-6) / 1000

    @property
    def jaw_reach(self) -> float:
        """How far the jaw tips stand ahead of B1's lens along the feed (mm): the TCP is in the
        middle of the prism, the tips half the jaw depth beyond it."""
        return self.gripper.jaw_depth / 2 - self.barriers.b1.offset.xi

    @property
    def safe_rescan_step(self) -> float:
        """The longest step along the feed before a rescan that keeps the jaws off the strip the
        last scan could not see (mm): that strip begins range_max ahead of the lens, and after
        the step a cable there must still be clear of the jaw tips by its radius."""
        return self.barriers.b1.range_max - self.jaw_reach - self.cable.diameter / 2

    @property
    def scan_distance(self) -> float:
        """d: from B1's lens at the start to the nominal cable's axis, along the feed (mm)."""
        f, s = self.gallows.fixture, self.skill.start
        return _dot((f.x - s.x, f.y - s.y, 0.0), self.xi) - self.barriers.b1.offset.xi

    @property
    def thick_cable(self) -> float:
        """The diameter of the cable of fault cable_too_thick (mm): by default 1.5 x the aperture."""
        diameter = self.faults.cable_too_thick.diameter
        return diameter if diameter is not None else 1.5 * self.gripper.aperture

    @property
    def window_box(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The work window's low and high corners in $BASE (mm): the cell file's, or the box the
        skill is made to move in from the taught start pose, WINDOW_MARGIN_MM around it: along
        eta the scan and a cable measured past its end, along xi up to the plug's window (the
        TCP ends at the cable), its height within WINDOW_MARGIN_MM."""
        w = self.work_window
        if w is not None:
            return (w.x[0], w.y[0], w.z[0]), (w.x[1], w.y[1], w.z[1])
        s, f, tol = self.skill.start, self.gallows.fixture, self.gallows.fixture_tolerance
        eta, xi = self.eta, self.xi
        reach = _dot((f.x - s.x, f.y - s.y, 0.0), xi) + abs(tol.x * xi[0]) + abs(tol.y * xi[1])
        m = WINDOW_MARGIN_MM
        along = (-m, self.skill.max_scan_length + self.end_run + m)
        across = (-m, max(reach, 0.0) + m)
        corners = [
            (s.x + a * eta[0] + b * xi[0], s.y + a * eta[1] + b * xi[1])
            for a in along
            for b in across
        ]
        xs, ys = [c[0] for c in corners], [c[1] for c in corners]
        return (min(xs), min(ys), s.z - m), (max(xs), max(ys), s.z + m)

    @property
    def eta(self) -> tuple[float, float, float]:
        return _unit(self.skill.scan_direction)

    @property
    def xi(self) -> tuple[float, float, float]:
        return _unit(self.skill.feed_direction)


def _ring_capacity(ring: float, wire_diameter: float) -> int:
    """How many wires of `wire_diameter` fit side by side on a ring of radius `ring`."""
    return int(math.pi / math.asin(min(1.0, wire_diameter / (2 * ring))) + 1e-9)


def _unit(v: list[float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(c * c for c in v))
    return (v[0] / n, v[1] / n, v[2] / n)


def _dot(p: tuple[float, ...], q: tuple[float, ...]) -> float:
    return sum(a * b for a, b in zip(p, q))


PROFILE_OF_CONTROLLER = {p.controller: p.name for p in PROFILES.values()}

# Names the generated module uses itself; the module may not be called like one of them.
GENERATED_ROUTINES = frozenset(
    [
        "ALIGN",
        "BACK_OFF",
        "CONFIRM_SIZE",
        "EDGE_RESULT",
        "FEED_LIN",
        "FEED_XI",
        "FIND_CABLE",
        "GRIPPER_CLOSE",
        "GRIPPER_OPEN",
        "OFFSET_POINT",
        "SCAN_END",
        "SCAN_ETA",
        "SCAN_LIN",
        "WATCH_START",
        "B1_BEGIN",
        "B1_END",
        "B1_TOO_LARGE",
        "B2_BEGIN",
        "B2_END",
        "B2_TOO_LARGE",
        "TELL_OPERATOR",
    ]
)

# Every other name the skill's files declare: data-list variables and constants, signals,
# parameters and locals (tests/test_render.py keeps the two sets complete).
GENERATED_DECLARED = frozenset(
    """
    ACC_PATH ACC_SAVE ADV_SAVE ALIGN_ETA ALPHA AT_END B1_IN B2_IN B2_TO_TCP BASE_GALLOWS
    BASE_SAVE CONFIRM_RUN DIR_X DIR_Y DIST DS DS_CONFIRM DS_FLICKER DS_LATCH DS_MAX DS_PULSE
    DS_SEEN D_MAX END_RUN ETA_X ETA_Y FEED_LEN FEED_STARTED FEED_X FEED_Y GRIP_TIME GRIP_WAIT
    GRP_CLOSE GRP_IS_CLOSED GRP_IS_OPEN GRP_OPEN GUARD_HIT GUARD_MS GUARD_TIMER HANDLE HAS_BEGIN
    HAS_CAND HAS_END LATENCY LAT_B1 LAT_B2 MARGIN MARGIN_B1 MARGIN_B2 MSG N N_MAX N_RESCANS
    N_SCAN N_TRY OPEN_RES OPT ORI_SAVE PAR PICK_FLICKERS PICK_RESULT PICK_SCANS PICK_TRIES
    P_ALIGN P_BACK P_BEGIN P_CAND_BEGIN P_CAND_END P_END P_FROM P_GOAL P_GRIP P_KEEP P_LINE
    P_MEAN P_SEEN P_START P_TO RES RESCANS RES_BAD_PARAM RES_BLOCKED RES_GRASP_FAILED
    RES_GRIPPER_FAULT RES_NOTHING RES_OK RES_RUNNING RES_TOO_LARGE RETRIES RETRY_FEED_SCALE
    SCAN_LEN TOOL_GRIPPER TOOL_SAVE TRAVEL T_IPO V VEL_ORI VEL_SAVE V_CONFIRM V_F V_FEED V_FEED_MAX V_GUARD
    V_LINE V_MOVE V_PATH_MAX V_S V_WATCH XI_X XI_Y
    """.split()  # noqa: SIM905 - a word list reads better as text
)
GENERATED_NAMES = GENERATED_ROUTINES | GENERATED_DECLARED

# Names skill.name may not take, and why (the module and its main routine bear it).
NAMES_TAKEN = (
    (GENERATED_ROUTINES, "is the name of one of the skill's own routines"),
    (
        GENERATED_DECLARED,
        (
            "is declared in the skill's own files (a variable, constant or parameter); the module "
            "and its main routine need a name of their own"
        ),
    ),
    (SYSTEM_TYPES, "is the name of a KRL data type"),
    (
        STANDARD_MODULES,
        (
            "is a module or routine of the controller's standard environment; a program of that "
            "name would replace or shadow it"
        ),
    ),
)


def io_problem(number: int, direction: str, profile: str) -> str | None:
    """Why a device cannot be wired to input or output `number` (direction "in" or "out") of
    this controller, or None."""
    facts = PROFILES[profile]
    if direction == "out":
        if number > facts.outputs:
            return f"{number} is beyond the {facts.outputs} outputs of profile {profile}"
        return None
    if number > facts.inputs:
        return f"{number} is beyond the {facts.wired_inputs} inputs of profile {profile}"
    if number > facts.wired_inputs:
        return (
            f"$IN[{number}] is the controller's own input on profile {profile}, "
            f"not one a device can be wired to (1..{facts.wired_inputs})"
        )
    return None


def _uncertainty_problems(simulation: Simulation) -> list[tuple[tuple[str, ...], str]]:
    """Each range of simulation.uncertainty names a numeric simulation key, and both of its ends
    are values that key may take, low first."""
    problems = []
    for key, (low, high) in simulation.uncertainty.items():
        where = ("simulation", "uncertainty", key)
        data = simulation.model_dump()
        node, parts = data, key.split(".")
        for part in parts[:-1]:
            node = node.get(part) if isinstance(node, dict) else None
        if (
            not isinstance(node, dict)
            or parts[-1] == "uncertainty"
            or not isinstance(node.get(parts[-1]), float)
        ):
            problems.append((where, f"{key} is no number of the simulation section"))
            continue
        if low > high:
            problems.append((where, f"the range {low:g}..{high:g} must start with its low end"))
            continue
        for end in (low, high):
            node[parts[-1]] = end
            try:
                Simulation.model_validate(data)
            except ValidationError as exc:
                message = exc.errors(include_url=False)[0]["msg"]
                problems.append((where, f"{end:g} is not a value {key} may take: {message}"))
                break
    return problems


def consistency_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """What the keys of a cell say together that is wrong, as (key path, message) pairs."""
    problems = list(_uncertainty_problems(cell.simulation))
    problems += _controller_problems(cell)
    problems += _io_problems(cell)
    directions = _direction_problems(cell)
    problems += directions
    # eta and xi themselves wrong: what is checked along them cannot be
    directions_ok = not any(path in _DIRECTION_KEYS for path, _ in directions)
    problems += _velocity_problems(cell)
    problems += _barrier_problems(cell)
    problems += _bundle_problems(cell)
    problems += _simulation_problems(cell)
    problems += _fault_problems(cell, directions_ok)
    problems += _interrupt_problems(cell)
    # Where the cable hangs against where the skill looks for it.
    if directions_ok:
        problems += _scan_geometry_problems(cell)
        problems += _reach_problems(cell)
    return problems


_DIRECTION_KEYS = (("skill", "scan_direction"), ("skill", "feed_direction"))


class _Problems(list):
    """(key path, message) pairs, as a check finds them."""

    def add(self, path: tuple[str, ...], message: str) -> None:
        self.append((path, message))


def _controller_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The profile against the controller, and the strings that reach the KRL files."""
    problems = _Problems()
    robot, skill = cell.robot, cell.skill
    profile = robot.kss_profile
    facts = PROFILES[profile]
    if PROFILE_OF_CONTROLLER[robot.controller] != profile:
        problems.add(
            ("robot", "kss_profile"),
            f"{profile!r} does not fit the {robot.controller}, whose profile is "
            f"{PROFILE_OF_CONTROLLER[robot.controller]!r}",
        )

    # Strings that reach the KRL files.
    name_problem = krl_name_problem(skill.name, facts.name_max) or next(
        (f"{skill.name!r} {why}" for names, why in NAMES_TAKEN if skill.name.upper() in names),
        None,
    )
    if name_problem:
        problems.add(("skill", "name"), name_problem)
    for path, text in ((("skill", "comment"), skill.comment), (("cable", "form"), cell.cable.form)):
        try:
            check_krl_text(text)
        except ValueError as exc:
            problems.add(path, str(exc))
    return problems


def _io_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The I/O numbers: each within the profile's, the valves and the inputs each their own."""
    problems = _Problems()
    io, profile = cell.io, cell.robot.kss_profile
    for key in (
        "gripper_open_out",
        "gripper_close_out",
        "gripper_opened_in",
        "gripper_closed_in",
        "b1_in",
        "b2_in",
    ):
        number = getattr(io, key)
        direction = "out" if key.endswith("_out") else "in"
        problem = None if number is None else io_problem(number, direction, profile)
        if problem:
            problems.add(("io", key), problem)
    if io.gripper_open_out == io.gripper_close_out:
        problems.add(("io", "gripper_close_out"), "is the same output as gripper_open_out")
    inputs = {
        "b1_in": io.b1_in,
        "b2_in": io.b2_in,
        "gripper_opened_in": io.gripper_opened_in,
        "gripper_closed_in": io.gripper_closed_in,
    }
    seen: dict[int, str] = {}
    for key, number in inputs.items():
        if number is None:
            continue
        if number in seen:
            problems.add(("io", key), f"is the same input as {seen[number]} ($IN[{number}])")
        seen.setdefault(number, key)
    return problems


def _direction_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The base frame, eta and xi, and the start pose's jaws against them."""
    problems = _Problems()
    robot, skill = cell.robot, cell.skill
    base = robot.base
    if abs(math.remainder(base.b, 360.0)) > 0.01 or abs(math.remainder(base.c, 360.0)) > 0.01:
        problems.add(
            ("robot", "base"),
            "b and c must be 0: the skill turns the gripper about "
            "the base's Z axis, which must stand vertical",
        )
    directions_ok = True
    for key in ("scan_direction", "feed_direction"):
        v = getattr(skill, key)
        if math.sqrt(sum(c * c for c in v)) < 1e-9:
            problems.add(("skill", key), "is the zero vector")
            directions_ok = False
        elif abs(_unit(v)[2]) > 1e-6:
            problems.add(("skill", key), "must be horizontal (z = 0 in the base frame)")
            directions_ok = False
    if directions_ok and abs(_dot(cell.eta, cell.xi)) > 1e-3:
        angle = math.degrees(math.acos(max(-1.0, min(1.0, _dot(cell.eta, cell.xi)))))
        problems.add(
            ("skill", "feed_direction"),
            f"must be perpendicular to scan_direction, the two are {angle:.1f} deg apart",
        )
        directions_ok = False
    if directions_ok:
        start_rot = skill.start.frame.rotation
        approach = rotate(start_rot, (0.0, 0.0, 1.0))
        closing = rotate(start_rot, (0.0, 1.0, 0.0))
        off = math.degrees(math.acos(max(-1.0, min(1.0, _dot(approach, cell.xi)))))
        if off > 1.0:
            problems.add(
                ("skill", "start"),
                f"turns the TCP's Z axis {off:.1f} deg away from "
                "feed_direction; at the start the jaws must point along the feed",
            )
        elif abs(_dot(closing, cell.eta)) < math.cos(math.radians(1.0)):
            problems.add(
                ("skill", "start"),
                "must close the jaws along scan_direction (the TCP's Y axis along it)",
            )
    return problems


def _velocity_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The velocities against the robot's path limit and V_FEED_MAX."""
    problems = _Problems()
    skill, model = cell.skill, MODELS[cell.robot.model]
    for key in ("v_scan", "v_feed", "v_move"):
        v = getattr(skill, key)
        if v > model.v_path_max:
            problems.add(
                ("skill", key),
                f"{v:g} m/s is more than the {model.name} moves on a "
                f"path ({model.v_path_max:g} m/s)",
            )

    if cell.v_feed_max <= 0:
        problems.add(
            ("barriers", "b2", "offset_xi"),
            f"B2's beam stands {cell.palm_distance:g} mm before the palm, no more than the "
            f"cable's {cell.cable.diameter:g} mm: the cable would reach the palm before B2 "
            "could see it pass",
        )
    elif skill.v_feed > cell.v_feed_max + 1e-9:
        problems.add(
            ("skill", "v_feed"),
            f"{skill.v_feed:g} m/s is too fast to stop the cable short of the palm: "
            f"{cell.palm_distance:g} mm behind B2's beam, the {cell.cable.diameter:g} mm "
            f"cable leaves {cell.palm_distance - cell.cable.diameter:g} mm for B2's delay "
            f"and BRAKE F at acc_path; at most {cell.v_feed_max:g} m/s",
        )
    return problems


def _barrier_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The barriers and the skill's limits: B1's range, the rescan step, the cable against the
    jaws, B2's beam, the feed's length, the guard's timer."""
    problems = _Problems()
    skill, b1, b2 = cell.skill, cell.barriers.b1, cell.barriers.b2
    profile = cell.robot.kss_profile
    facts = PROFILES[profile]
    if b1.range_min >= b1.range_max:
        problems.add(
            ("barriers", "b1", "range_min"),
            f"{b1.range_min:g} mm is not below range_max {b1.range_max:g} mm",
        )
    elif cell.d_max > b1.range_max - b1.range_min + 1e-9:
        problems.add(
            ("skill", "d_max"),
            f"{cell.d_max:g} mm is more than B1's range {b1.range_min:g}..{b1.range_max:g} mm "
            "covers: a rescan would leave a strip the barrier never sees",
        )
    elif cell.d_max > cell.safe_rescan_step + 1e-9:
        problems.add(
            ("skill", "d_max"),
            f"{cell.d_max:g} mm is too long a rescan step: the jaw tips reach "
            f"{cell.jaw_reach:g} mm ahead of B1's lens, so the rescan would sweep them through "
            f"a {cell.cable.diameter:g} mm cable that hung just beyond B1's range "
            f"({b1.range_max:g} mm) in the scan before; at most {cell.safe_rescan_step:g} mm",
        )
    # A cable the skill can never pick (issue 29): one no wider than a millimetre is a unit
    # slip (a bare number is mm: `0.018` for 18 mm builds a hair), one wider than the jaws'
    # aperture cannot enter them.
    diameter = cell.cable.diameter
    if diameter < CABLE_DIAMETER_MIN_MM:
        meant = diameter * 1000
        slip = (
            f"; a bare number is in mm: did you mean {meant:g} mm (`{diameter:g} m`)?"
            if CABLE_DIAMETER_MIN_MM <= meant <= cell.gripper.aperture
            else ""
        )
        problems.add(
            ("cable", "diameter"),
            f"{diameter:g} mm is no cable form a parallel gripper picks (at least "
            f"{CABLE_DIAMETER_MIN_MM:g} mm){slip}",
        )
    elif diameter > cell.gripper.aperture:
        problems.add(
            ("cable", "diameter"),
            f"{diameter:g} mm does not fit between the jaws ({cell.gripper.aperture:g} mm "
            "aperture): the skill would refuse it as too large every time; at most "
            f"{cell.gripper.aperture:g} mm",
        )
    if skill.delta_s_max >= cell.gripper.aperture:
        problems.add(
            ("skill", "delta_s_max"),
            f"{skill.delta_s_max:g} mm must be smaller than the jaw aperture "
            f"{cell.gripper.aperture:g} mm, or a too large object would be gripped",
        )
    half_depth = cell.gripper.jaw_depth / 2
    if not -half_depth < b2.offset_xi < half_depth:
        problems.add(
            ("barriers", "b2", "offset_xi"),
            f"{b2.offset_xi:g} mm puts B2's beam outside the jaws, which reach from the palm "
            f"({-half_depth:g} mm) to the tips ({half_depth:g} mm, gripper.jaw_depth / 2 "
            "each side of the TCP): the feed would never bring the cable into it before the "
            "palm, or already before the jaws",
        )
    reach_needed = b1.range_max + b1.offset.xi - b2.offset_xi + skill.delta_s_max
    if skill.max_feed_length < reach_needed:
        problems.add(
            ("skill", "max_feed_length"),
            f"{skill.max_feed_length:g} mm is too short: B2 must be able to pass a "
            f"cable at the far end of B1's range, {reach_needed:g} mm away",
        )
    if skill.guard_timer > facts.timers:
        problems.add(
            ("skill", "guard_timer"),
            f"$TIMER[{skill.guard_timer}] does not exist "
            f"on profile {profile} ({facts.timers} timers)",
        )
    return problems


def _bundle_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """A bundle's wires: their diameter, and that they fit side by side in it."""
    problems = _Problems()
    cable = cell.cable
    if cable.wires > 1:
        if cable.wire_diameter is None:
            problems.add(
                ("cable", "wires"), f"a bundle of {cable.wires} wires needs cable.wire_diameter"
            )
        elif cable.wire_diameter >= cable.diameter:
            problems.add(
                ("cable", "wire_diameter"),
                f"{cable.wire_diameter:g} mm: a single wire must be thinner than the "
                f"{cable.diameter:g} mm bundle",
            )
        else:
            ring = (cable.diameter - cable.wire_diameter) / 2
            if _ring_capacity(ring, cable.wire_diameter) < cable.wires:
                problems.add(
                    ("cable", "wires"),
                    f"{cable.wires} wires of {cable.wire_diameter:g} mm do not fit side by side "
                    f"in a {cable.diameter:g} mm bundle (at most "
                    f"{_ring_capacity(ring, cable.wire_diameter)})",
                )
    return problems


def _simulation_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The physical cell's parameters that contradict each other."""
    problems = _Problems()
    sim = cell.simulation
    if (
        "pulse_period" in sim.b1.model_fields_set
        and sim.b1.pulses * sim.b1.pulse_period > cell.barriers.b1.response_time + 1e-9
    ):
        problems.add(
            ("simulation", "b1", "pulse_period"),
            f"{sim.b1.pulses} pulses of {sim.b1.pulse_period * 1000:g} ms take longer than "
            f"B1's response time of {cell.barriers.b1.response_time * 1000:g} ms",
        )
    if sim.b1.spot_diameter_far < sim.b1.spot_diameter_lens:
        problems.add(
            ("simulation", "b1", "spot_diameter_far"),
            f"{sim.b1.spot_diameter_far:g} mm is smaller than the spot at the lens "
            f"({sim.b1.spot_diameter_lens:g} mm): a diffuse sensor's beam diverges",
        )
    if sim.b2.blocked_share_off >= sim.b2.blocked_share_on:
        problems.add(
            ("simulation", "b2", "blocked_share_off"),
            f"{sim.b2.blocked_share_off:g} must be "
            f"below blocked_share_on {sim.b2.blocked_share_on:g} (the hysteresis)",
        )
    return problems


def _interrupt_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The interrupt numbers: each the profile's, each used once, each end after its begin."""
    problems = _Problems()
    skill = cell.skill
    facts = PROFILES[cell.robot.kss_profile]
    numbers: dict[int, str] = {}
    for key, number in skill.interrupts.model_dump().items():
        problem = facts.interrupt_problem(number)
        if problem:
            problems.add(("skill", "interrupts", key), problem)
        elif number in numbers:
            problems.add(("skill", "interrupts", key), f"{number} is used by {numbers[number]} too")
        numbers.setdefault(number, key)
    for barrier in ("b1", "b2"):
        begin = getattr(skill.interrupts, f"{barrier}_begin")
        end = getattr(skill.interrupts, f"{barrier}_end")
        if begin > end:
            problems.add(
                ("skill", "interrupts", f"{barrier}_end"),
                f"{end} has a higher priority than {barrier}_begin ({begin}); the "
                "begin handler must run first, so give it the smaller number",
            )
    return problems


def _fault_problems(cell: Cell, directions_ok: bool) -> list[tuple[tuple[str, ...], str]]:
    """A fault must be one: a cable too thick to grip, a velocity the skill must refuse, a
    fixture beyond its tolerance."""
    faults = cell.faults
    problems: list[tuple[tuple[str, ...], str]] = []
    for n, name in enumerate(faults.active):
        if name in faults.active[:n]:
            problems.append((("faults", "active"), f"lists {name} twice"))
    if cell.thick_cable <= cell.gripper.aperture:
        problems.append(
            (
                ("faults", "cable_too_thick", "diameter"),
                (
                    f"{cell.thick_cable:g} mm fits the jaws' {cell.gripper.aperture:g} mm "
                    "aperture: that cable is not too thick to grip"
                ),
            )
        )
    v_path_max = MODELS[cell.robot.model].v_path_max
    if 0 < faults.bad_velocity.v_scan <= v_path_max:
        problems.append(
            (
                ("faults", "bad_velocity", "v_scan"),
                (
                    f"{faults.bad_velocity.v_scan:g} m/s is a good scan velocity "
                    f"(0 < v <= {v_path_max:g} m/s): the call is not a bad one"
                ),
            )
        )
    shift = faults.fixture_displaced
    if not directions_ok:
        return problems
    moved = [shift.eta * e + shift.xi * x for e, x in zip(cell.eta, cell.xi)]
    moved[2] += shift.z
    tolerance = cell.gallows.fixture_tolerance
    if all(abs(m) <= t + 1e-9 for m, t in zip(moved, (tolerance.x, tolerance.y, tolerance.z))):
        problems.append(
            (
                ("faults", "fixture_displaced"),
                "lies within gallows.fixture_tolerance: the fixture is not displaced beyond it",
            )
        )
    return problems


def _scan_geometry_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    skill, b1, gallows = cell.skill, cell.barriers.b1, cell.gallows
    start = skill.start
    lens = tuple(
        p + b1.offset.eta * e + b1.offset.xi * x
        for p, e, x in zip((start.x, start.y, start.z), cell.eta, cell.xi)
    )
    fixture = (gallows.fixture.x, gallows.fixture.y, gallows.fixture.z)
    rel = tuple(f - p for f, p in zip(fixture, lens))
    along = _dot(rel, cell.eta)
    ahead = _dot(rel, cell.xi)
    problems: list[tuple[tuple[str, ...], str]] = []

    def add(path: tuple[str, ...], message: str) -> None:
        problems.append((path, message))

    if not 0.0 < along < skill.max_scan_length:
        add(
            ("skill", "start"),
            f"the scan from here along scan_direction does not pass the fixture: it lies "
            f"{along:.0f} mm along the scan, which is {skill.max_scan_length:g} mm long",
        )
    farthest = b1.range_max + skill.rescans * cell.d_max
    if not b1.range_min <= ahead <= farthest:
        add(
            ("skill", "start"),
            f"the fixture is {ahead:.0f} mm ahead of B1 along feed_direction; B1 sees "
            f"{b1.range_min:g}..{farthest:g} mm with {skill.rescans} rescans",
        )
    bottom = fixture[2] - cell.cable.length
    if not bottom < start.z < fixture[2]:
        add(
            ("skill", "start", "z"),
            f"{start.z:g} mm is not between the fixture ({fixture[2]:g} mm) and the "
            f"cable's end ({bottom:g} mm)",
        )
    elif not bottom < start.z + b1.offset.z < fixture[2]:
        add(
            ("barriers", "b1", "offset", "z"),
            f"{b1.offset.z:g} mm puts B1's lens at {start.z + b1.offset.z:g} mm height, where "
            f"no cable hangs: it hangs from the fixture ({fixture[2]:g} mm) to its end "
            f"({bottom:g} mm), so B1 would never see it",
        )
    return problems


def _reach_problems(cell: Cell) -> list[tuple[tuple[str, ...], str]]:
    """The start pose and the farthest points of the skill's motions must be reachable."""
    skill = cell.skill
    model = MODELS[cell.robot.model]
    start = skill.start.frame
    farthest_xi = skill.rescans * cell.d_max + skill.max_feed_length
    corners = {
        "the start pose": (0.0, 0.0),
        "the end of the scan": (skill.max_scan_length + cell.end_run, 0.0),
        "the farthest feed": (skill.max_scan_length, farthest_xi),
        "the feed at the scan's start": (0.0, farthest_xi),
    }
    for label, (s_eta, s_xi) in corners.items():
        pose = Frame(
            start.x + s_eta * cell.eta[0] + s_xi * cell.xi[0],
            start.y + s_eta * cell.eta[1] + s_xi * cell.xi[1],
            start.z,
            start.a,
            start.b,
            start.c,
        )
        problem = reach_problem(
            model, wrist_point(model, cell.robot.base.frame, cell.robot.tool.frame, pose)
        )
        if problem:
            return [(("skill", "start"), f"{label} is outside the {model.name}'s reach: {problem}")]
    return []


def pydantic_findings(exc: ValidationError, file: str, lines) -> list[Finding]:
    findings = []
    for error in exc.errors(include_url=False):
        loc = tuple(
            p for p in error["loc"] if not (isinstance(p, str) and p.startswith("function-"))
        )
        kind = error["type"]
        if kind == "missing":
            message = "is missing"
        elif kind == "extra_forbidden":
            message = "is not a key of this section"
        elif kind in ("model_type", "model_attributes_type", "dict_type"):
            message = "must be a section (a mapping of keys)"
        elif kind == "value_error":  # a check of ours: its own words
            message = str(error["ctx"]["error"])
        else:
            message = error["msg"]
            message = message[0].lower() + message[1:] if message else message
            given = error.get("input")
            if not kind.startswith("quantity") and isinstance(given, (str, int, float, bool)):
                message += f", got {given!r}"
        line, col = line_of(lines, loc)
        findings.append(Finding(file, line, col, message, ".".join(str(p) for p in loc)))
    return findings


def load_cell(path: str | Path) -> Cell:
    """Read and validate a cell file; raise InputError with every finding."""
    path = Path(path)
    name = str(path)
    data, lines = load_yaml_file(path)
    if not isinstance(data, dict):
        raise InputError([Finding(name, 1, 1, "must be a mapping of sections (robot, io, ...)")])
    try:
        cell = Cell.model_validate(data)
    except ValidationError as exc:
        raise InputError(pydantic_findings(exc, name, lines)) from None
    problems = consistency_problems(cell)
    if problems:
        raise InputError(
            [
                Finding(name, *line_of(lines, key), message, ".".join(key))
                for key, message in problems
            ]
        )
    return cell
