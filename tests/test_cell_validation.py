"""Bad cell files: each is refused with exit 2, a message naming file, line and key, and no output."""

from __future__ import annotations

import pytest

from krlgen.model.cell import load_cell
from krlgen.model.diagnostics import InputError
from support import SAMPLE_CELLS, line_of, mutate
from support.cli import exit_code_of

START = "start: {x: 80 mm, y: 70 mm, z: 800 mm, a: 0 deg, b: 90 deg, c: 0 deg}"

# (id, text to replace, replacement, key path, message fragment, text on the reported line)
BAD_CELLS = [
    (
        "unknown key",
        "  jaw_shape: prism",
        "  jaw_shape: prism\n  colour: red",
        "gripper.colour",
        "is not a key of this section",
        "colour: red",
    ),
    (
        "missing key",
        "  b1_in: 17                  # $IN: B1, reflex barrier on top of the gripper\n",
        "",
        "io.b1_in",
        "is missing",
        "io:",
    ),
    (
        "wrong type",
        "rescans: 2",
        "rescans: many",
        "skill.rescans",
        "input should be a valid integer, got 'many'",
        "rescans: many",
    ),
    (
        "boolean for a count",
        "rescans: 2",
        "rescans: yes",
        "skill.rescans",
        "input should be a valid integer, got True",
        "rescans: yes",
    ),
    (
        "fractional count",
        "retries: 2",
        "retries: 1.5",
        "skill.retries",
        "input should be a valid integer, got 1.5",
        "retries: 1.5",
    ),
    (
        "unit of another kind",
        "aperture: 20 mm",
        "aperture: 20 kg",
        "gripper.aperture",
        "expects a length in mm, cm, m, got the unit 'kg'",
        "aperture: 20 kg",
    ),
    (
        "no number",
        "closing_time: 0.15 s",
        "closing_time: soon",
        "gripper.closing_time",
        "expects a time such as '20 s', got 'soon'",
        "closing_time: soon",
    ),
    (
        "angle out of range",
        "alpha: 2 deg",
        "alpha: 60 deg",
        "barriers.b1.alpha",
        "must be less than 45 deg, got 60 deg",
        "alpha: 60 deg",
    ),
    (
        "negative time",
        "closing_time: 0.15 s",
        "closing_time: -150 ms",
        "gripper.closing_time",
        "must be more than 0 s, got -0.15 s",
        "closing_time: -150 ms",
    ),
    (
        "unknown choice",
        "surface: black_tape",
        "surface: chrome",
        "cable.surface",
        "input should be 'black_tape', 'white_pvc' or 'coloured_bundle'",
        "surface: chrome",
    ),
    (
        "unknown controller",
        "controller: KR C1",
        "controller: KR C3",
        "robot.controller",
        "input should be 'KR C1', 'KR C2' or 'KR C4'",
        "controller: KR C3",
    ),
    (
        "section is no mapping",
        (
            "gripper:\n  aperture: 20 mm\n  jaw_shape: prism\n  jaw_depth: 40 mm\n"
            "  closing_time: 0.15 s\n  force_limit: 20 N\n"
        ),
        "gripper: 5\n",
        "gripper",
        "must be a section (a mapping of keys)",
        "gripper: 5",
    ),
    (
        "key given twice",
        "  jaw_shape: prism",
        "  jaw_shape: prism\n  jaw_shape: flat",
        "gripper.jaw_shape",
        "is given twice",
        "jaw_shape: flat",
    ),
    (
        "cable diameter in metres, read as mm",
        "  diameter: 13 mm",
        "  diameter: 0.018",
        "cable.diameter",
        (
            "0.018 mm is no cable form a parallel gripper picks (at least 1 mm); a bare number "
            "is in mm: did you mean 18 mm (`0.018 m`)?"
        ),
        "  diameter: 0.018",
    ),
    (
        "cable thinner than a millimetre",
        "  diameter: 13 mm",
        "  diameter: 0.5 mm",
        "cable.diameter",
        "0.5 mm is no cable form a parallel gripper picks (at least 1 mm)",
        "  diameter: 0.5 mm",
    ),
    (
        "cable wider than the jaws",
        "  diameter: 13 mm",
        "  diameter: 21 mm",
        "cable.diameter",
        (
            "21 mm does not fit between the jaws (20 mm aperture): the skill would refuse it as "
            "too large every time; at most 20 mm"
        ),
        "  diameter: 21 mm",
    ),
    (
        "delta_s_max not below the aperture",
        "delta_s_max: 15 mm",
        "delta_s_max: 20 mm",
        "skill.delta_s_max",
        "20 mm must be smaller than the jaw aperture 20 mm",
        "delta_s_max: 20 mm",
    ),
    (
        "v_scan above the robot",
        "v_scan: 0.2 m/s",
        "v_scan: 2500 mm/s",
        "skill.v_scan",
        "2.5 m/s is more than the KR 15 moves on a path (2 m/s)",
        "v_scan: 2500 mm/s",
    ),
    (
        "start beyond reach",
        START + "   # in $BASE",
        START.replace("x: 80 mm", "x: 1480 mm") + "   # in $BASE",
        "skill.start",
        "the start pose is outside the KR 15's reach: the wrist point is",
        "x: 1480 mm",
    ),
    (
        "interrupt 3",
        "b1_begin: 21",
        "b1_begin: 3",
        "skill.interrupts.b1_begin",
        "3 is reserved: the standard programs declare IR_STOPM",
        "b1_begin: 3",
    ),
    (
        "system interrupt range",
        "too_large: 25",
        "too_large: 50",
        "skill.interrupts.too_large",
        "50 lies in 40..80, which the controller reserves",
        "too_large: 50",
    ),
    (
        "interrupt above 128",
        "b2_end: 24",
        "b2_end: 129",
        "skill.interrupts.b2_end",
        "input should be less than or equal to 128, got 129",
        "b2_end: 129",
    ),
    (
        "interrupt used twice",
        "b2_begin: 23",
        "b2_begin: 21",
        "skill.interrupts.b2_begin",
        "21 is used by b1_begin too",
        "b2_begin: 21",
    ),
    (
        "end edge before begin edge",
        "b1_begin: 21, b1_end: 22",
        "b1_begin: 22, b1_end: 21",
        "skill.interrupts.b1_end",
        "21 has a higher priority than b1_begin (22)",
        "b1_begin: 22",
    ),
    (
        "name no KRL identifier",
        "name: PICK_DLO",
        "name: 1PICK",
        "skill.name",
        "'1PICK' is no KRL name",
        "name: 1PICK",
    ),
    (
        "name too long",
        "name: PICK_DLO",
        "name: PICK_THE_CABLE_FROM_GALLOWS",
        "skill.name",
        "'PICK_THE_CABLE_FROM_GALLOWS' has 27 characters, KRL allows at most 24",
        "name: PICK_THE",
    ),
    (
        "name a keyword",
        "name: PICK_DLO",
        "name: Interrupt",
        "skill.name",
        "'Interrupt' is a KRL keyword",
        "name: Interrupt",
    ),
    (
        "name of a skill routine",
        "name: PICK_DLO",
        "name: scan_eta",
        "skill.name",
        "'scan_eta' is the name of one of the skill's own routines",
        "name: scan_eta",
    ),
    (
        "profile of another controller",
        "kss_profile: krc1",
        "kss_profile: krc4",
        "robot.kss_profile",
        "'krc4' does not fit the KR C1, whose profile is 'krc1'",
        "kss_profile: krc4",
    ),
    (
        "rescan step that sweeps the jaws through the unseen strip",
        "d_max: 60 mm",
        "d_max: 70 mm",
        "skill.d_max",
        "70 mm is too long a rescan step: the jaw tips reach 30 mm ahead of B1's lens",
        "d_max: 70 mm",
    ),
    (
        "rescan step beyond the range",
        "d_max: 60 mm",
        "d_max: 100 mm",
        "skill.d_max",
        "100 mm is more than B1's range 15..100 mm covers",
        "d_max: 100 mm",
    ),
    (
        "empty measuring range",
        "range_min: 15 mm",
        "range_min: 100 mm",
        "barriers.b1.range_min",
        "100 mm is not below range_max 100 mm",
        "range_min: 100 mm",
    ),
    (
        "directions not perpendicular",
        "feed_direction: [1, 0, 0]",
        "feed_direction: [1, 1, 0]",
        "skill.feed_direction",
        "must be perpendicular to scan_direction, the two are 45.0 deg apart",
        "feed_direction: [1, 1, 0]",
    ),
    (
        "direction not horizontal",
        "scan_direction: [0, 1, 0]",
        "scan_direction: [0, 1, 1]",
        "skill.scan_direction",
        "must be horizontal",
        "scan_direction: [0, 1, 1]",
    ),
    (
        "direction with two components",
        "scan_direction: [0, 1, 0]",
        "scan_direction: [0, 1]",
        "skill.scan_direction",
        "list should have at least 3 items",
        "scan_direction: [0, 1]",
    ),
    (
        "tilted base",
        "base: {x: 1000 mm, y: -250 mm, z: 0 mm, a: 0 deg, b: 0 deg",
        "base: {x: 1000 mm, y: -250 mm, z: 0 mm, a: 0 deg, b: 5 deg",
        "robot.base",
        "b and c must be 0",
        "base: {x: 1000 mm",
    ),
    (
        "one input for both barriers",
        "b2_in: 18",
        "b2_in: 17",
        "io.b2_in",
        "is the same input as b1_in ($IN[17])",
        "b2_in: 17",
    ),
    (
        "input beyond the KR C1",
        "b1_in: 17",
        "b1_in: 2000",
        "io.b1_in",
        "2000 is beyond the 1024 inputs of profile krc1",
        "b1_in: 2000",
    ),
    (
        "timer beyond the KR C1",
        "guard_timer: 1",
        "guard_timer: 20",
        "skill.guard_timer",
        "$TIMER[20] does not exist on profile krc1 (16 timers)",
        "guard_timer: 20",
    ),
    (
        "feed too short",
        "max_feed_length: 150 mm",
        "max_feed_length: 100 mm",
        "skill.max_feed_length",
        "100 mm is too short: B2 must be able to pass a cable",
        "max_feed_length: 100",
    ),
    (
        "start below the cable's end",
        START,
        START.replace("z: 800 mm", "z: 300 mm"),
        "skill.start.z",
        "300 mm is not between the fixture (1100 mm) and the cable's end (400 mm)",
        "z: 300 mm",
    ),
    (
        "scan misses the fixture",
        "fixture: {x: 150 mm, y: 250 mm",
        "fixture: {x: 150 mm, y: 450 mm",
        "skill.start",
        "the scan from here along scan_direction does not pass the fixture",
        START,
    ),
    (
        "fixture out of B1's reach",
        "fixture: {x: 150 mm, y: 250 mm",
        "fixture: {x: 400 mm, y: 250 mm",
        "skill.start",
        "the fixture is 330 mm ahead of B1 along feed_direction; B1 sees 15..220 mm",
        START,
    ),
    (
        "jaws not along the feed",
        START,
        START.replace("b: 90 deg", "b: 0 deg"),
        "skill.start",
        "turns the TCP's Z axis 90.0 deg away from feed_direction",
        "z: 800 mm, a: 0 deg, b: 0 deg",
    ),
    (
        "quote in a comment",
        "comment: Pick up cable form A at the gallows",
        'comment: Pick "A"',
        "skill.comment",
        "contains the quote '\"'",
        "comment: Pick",
    ),
    (
        "line break in a comment",
        "comment: Pick up cable form A at the gallows",
        'comment: "Pick\\nEND"',
        "skill.comment",
        "contains a line break",
        'comment: "Pick',
    ),
    (
        "non-ASCII text",
        "form: A (black textile tape)",
        "form: A (schwarzes Gewebeband, 13 mm \u00d8)",
        "cable.form",
        "contains '\u00d8', not 7-bit ASCII",
        "form: A (schwarzes",
    ),
    (
        "fold marker in a comment",
        "comment: Pick up cable form A at the gallows",
        "comment: ENDFOLD",
        "skill.comment",
        "looks like a fold marker",
        "comment: ENDFOLD",
    ),
    (
        "B1's pulses slower than its response time",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nsimulation:\n  b1:\n    pulse_period: 6 ms\n",
        "simulation.b1.pulse_period",
        "3 pulses of 6 ms take longer than B1's response time of 15 ms",
        "pulse_period: 6 ms",
    ),
    (
        "unknown simulation key",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nsimulation:\n  gravity: 9.81\n",
        "simulation.gravity",
        "is not a key of this section",
        "gravity: 9.81",
    ),
    (
        "unknown fault",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  active: [b1_dead, b3_dead]\n",
        "faults.active.1",
        "input should be 'b1_dead', 'b1_stuck_on',",
        "active: [b1_dead, b3_dead]",
    ),
    (
        "fault listed twice",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  active:\n    - no_cable\n    - no_cable\n",
        "faults.active",
        "lists no_cable twice",
        "  active:\n",
    ),
    (
        "too-thick cable that fits the jaws",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  cable_too_thick: {diameter: 1.5 cm}\n",
        "faults.cable_too_thick.diameter",
        "15 mm fits the jaws' 20 mm aperture: that cable is not too thick to grip",
        "cable_too_thick: {diameter: 1.5 cm}",
    ),
    (
        "fixture displaced within its tolerance",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  fixture_displaced: {xi: 5 mm}\n",
        "faults.fixture_displaced",
        "lies within gallows.fixture_tolerance: the fixture is not displaced beyond it",
        "fixture_displaced: {xi: 5 mm}",
    ),
    (
        "no delay",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  detection_delayed:\n    ticks: 0\n",
        "faults.detection_delayed.ticks",
        "input should be greater than or equal to 1, got 0",
        "ticks: 0",
    ),
    (
        "swing amplitude in the wrong unit",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  cable_swings: {amplitude: 10 deg}\n",
        "faults.cable_swings.amplitude",
        "expects a length in mm, cm, m, got the unit 'deg'",
        "cable_swings: {amplitude: 10 deg}",
    ),
    (
        "bad velocity that the skill accepts",
        "  bending_stiffness: 0.02 N*m^2\n",
        "  bending_stiffness: 0.02 N*m^2\nfaults:\n  bad_velocity: {v_scan: 0.5 m/s}\n",
        "faults.bad_velocity.v_scan",
        "0.5 m/s is a good scan velocity (0 < v <= 2 m/s): the call is not a bad one",
        "bad_velocity: {v_scan: 0.5 m/s}",
    ),
    (
        "B2's beam beyond the jaw tips (issue 14)",
        "offset_xi: 0 mm",
        "offset_xi: 500 mm",
        "barriers.b2.offset_xi",
        "500 mm puts B2's beam outside the jaws, which reach from the palm (-20 mm) to the tips",
        "offset_xi: 500 mm",
    ),
    (
        "B1's lens below the cable's end (issue 14)",
        "z: 45 mm}",
        "z: -5000 mm}",
        "barriers.b1.offset.z",
        "-5000 mm puts B1's lens at -4200 mm height, where no cable hangs",
        "offset: {eta: 30 mm",
    ),
    (
        "B1's offset empty (issue 14)",
        "offset: {eta: 30 mm, xi: -10 mm, z: 45 mm}",
        "offset: {}",
        "barriers.b1.offset.eta",
        "is missing",
        "offset: {}",
    ),
    (
        "a velocity below what a literal carries (issue 14)",
        "v_scan: 0.2 m/s",
        "v_scan: 1e-300 m/s",
        "skill.v_scan",
        "must be at least 0.0001 m/s (the program's REAL literals have 4 decimals), got 1e-300",
        "v_scan: 1e-300",
    ),
    (
        "a subnormal velocity YAML 1.1 reads as text (issue 14)",
        "v_scan: 0.2 m/s",
        "v_scan: 1e-320",
        "skill.v_scan",
        "must be at least 0.0001 m/s",
        "v_scan: 1e-320",
    ),
    (
        "an integer beyond every float (issue 14)",
        "v_scan: 0.2 m/s",
        "v_scan: 1" + "0" * 400,
        "skill.v_scan",
        "expects a finite velocity, got a number of 401 digits",
        "v_scan: 1000",
    ),
    (
        "an integer beyond every float for a length (issue 14)",
        "aperture: 20 mm",
        "aperture: 2" + "0" * 310,
        "gripper.aperture",
        "expects a finite length, got a number of 311 digits",
        "aperture: 2000",
    ),
    (
        "name CP (issue 14)",
        "name: PICK_DLO",
        "name: CP",
        "skill.name",
        "'CP' is the name of a KRL data type",
        "name: CP",
    ),
    (
        "name ORI_TYPE (issue 14)",
        "name: PICK_DLO",
        "name: ORI_TYPE",
        "skill.name",
        "'ORI_TYPE' is the name of a KRL data type",
        "name: ORI_TYPE",
    ),
    (
        "name FRAME (issue 14)",
        "name: PICK_DLO",
        "name: FRAME",
        "skill.name",
        "'FRAME' is the name of a KRL data type",
        "name: FRAME",
    ),
    (
        "name POS (issue 14)",
        "name: PICK_DLO",
        "name: POS",
        "skill.name",
        "'POS' is the name of a KRL data type",
        "name: POS",
    ),
    (
        "name E6POS (issue 14)",
        "name: PICK_DLO",
        "name: E6POS",
        "skill.name",
        "'E6POS' is the name of a KRL data type",
        "name: E6POS",
    ),
    (
        "name AXIS (issue 14)",
        "name: PICK_DLO",
        "name: AXIS",
        "skill.name",
        "'AXIS' is the name of a KRL data type",
        "name: AXIS",
    ),
    (
        "name BAS (issue 14)",
        "name: PICK_DLO",
        "name: BAS",
        "skill.name",
        "'BAS' is a module or routine of the controller's standard environment",
        "name: BAS",
    ),
    (
        "name IR_STOPM (issue 14)",
        "name: PICK_DLO",
        "name: IR_STOPM",
        "skill.name",
        "'IR_STOPM' is a module or routine of the controller's standard environment",
        "name: IR_STOPM",
    ),
    (
        "name CELL (issue 14)",
        "name: PICK_DLO",
        "name: CELL",
        "skill.name",
        "'CELL' is a module or routine of the controller's standard environment",
        "name: CELL",
    ),
    (
        "name SPS (issue 14)",
        "name: PICK_DLO",
        "name: SPS",
        "skill.name",
        "'SPS' is a module or routine of the controller's standard environment",
        "name: SPS",
    ),
    (
        "name RES_OK (issue 14)",
        "name: PICK_DLO",
        "name: RES_OK",
        "skill.name",
        "'RES_OK' is declared in the skill's own files",
        "name: RES_OK",
    ),
    (
        "name PICK_RESULT (issue 14)",
        "name: PICK_DLO",
        "name: PICK_RESULT",
        "skill.name",
        "'PICK_RESULT' is declared in the skill's own files",
        "name: PICK_RESULT",
    ),
    (
        "a feed too fast to stop the cable before the palm (issue 13)",
        "v_feed: 0.1 m/s",
        "v_feed: 0.2 m/s",
        "skill.v_feed",
        (
            "0.2 m/s is too fast to stop the cable short of the palm: 20 mm behind B2's beam, "
            "the 13 mm cable leaves 7 mm for B2's delay and BRAKE F at acc_path; at most 0.14 m/s"
        ),
        "v_feed: 0.2 m/s",
    ),
    (
        "B2's beam nearer the palm than the cable is thick (issue 13)",
        "offset_xi: 0 mm",
        "offset_xi: -10 mm",
        "barriers.b2.offset_xi",
        "B2's beam stands 10 mm before the palm, no more than the cable's 13 mm",
        "offset_xi: -10 mm",
    ),
    (
        "name V_S (issue 14)",
        "name: PICK_DLO",
        "name: V_S",
        "skill.name",
        "'V_S' is declared in the skill's own files",
        "name: V_S",
    ),
]


@pytest.mark.parametrize("case", BAD_CELLS, ids=[c[0] for c in BAD_CELLS])
def test_bad_cell_is_refused_with_file_line_and_key(case, sample_text, tmp_path, run_cli):
    _, old, new, key, fragment, on_line = case
    text = mutate(sample_text, old, new)
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    out = tmp_path / "KRC"
    result = run_cli("build", cell_file, "-o", out, catch_exceptions=True)
    assert exit_code_of(result) == 2, result.output  # an exit 2, not an exception
    line = line_of(text, on_line)
    assert f"{cell_file}:{line}:" in result.stderr
    assert f": error: {key}: {fragment}" in result.stderr
    assert not out.exists(), "nothing may be written for a bad cell"


def test_the_bad_cell_list_covers_more_than_fifteen_distinct_keys():
    assert len({case[3] for case in BAD_CELLS}) > 15


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("- robot\n- io\n", "must be a mapping of sections"),
        ("", "must be a mapping of sections"),
        ("robot: {model: KR 15\n", "not valid YAML"),
    ],
    ids=["a list", "empty", "unclosed brace"],
)
def test_file_that_is_no_cell_is_refused(content, fragment, tmp_path, run_cli):
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(content, encoding="utf-8")
    result = run_cli("build", cell_file, "-o", tmp_path / "KRC")
    assert result.exit_code == 2
    assert fragment in result.stderr
    assert str(cell_file) in result.stderr


def test_bytes_that_are_not_utf8_are_refused_with_their_line(sample_text, tmp_path, run_cli):
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_bytes(sample_text.encode("utf-8").replace(b"black_tape", b"schwarz \xe4"))
    result = run_cli("build", cell_file, "-o", tmp_path / "KRC")
    assert result.exit_code == 2
    assert (
        f"{cell_file}:{line_of(sample_text, 'surface: black_tape')}:1: error: is not UTF-8 text"
        in result.stderr
    )


def test_missing_cell_file_is_refused(tmp_path, run_cli):
    result = run_cli("build", tmp_path / "nope.yaml", "-o", tmp_path / "KRC")
    assert result.exit_code == 2
    assert "nope.yaml:1:1: error: cannot be read: No such file or directory" in result.stderr


def test_every_finding_is_reported_not_just_the_first(sample_text, tmp_path):
    text = mutate(sample_text, "aperture: 20 mm", "aperture: 20 kg")
    text = mutate(text, "rescans: 2", "rescans: many")
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_cell(cell_file)
    assert [f.key for f in exc.value.findings] == ["gripper.aperture", "skill.rescans"]


@pytest.mark.parametrize("path", SAMPLE_CELLS, ids=[p.name for p in SAMPLE_CELLS])
def test_every_sample_cell_is_valid(path):
    cell = load_cell(path)
    assert cell.skill.v_scan > 0


def test_bare_numbers_are_read_in_the_keys_unit(sample_text, tmp_path):
    text = mutate(sample_text, "aperture: 20 mm", "aperture: 2 cm")
    text = mutate(text, "response_time: 15 ms", "response_time: 0.015")
    text = mutate(text, "v_scan: 0.2 m/s", "v_scan: 200 mm/s")
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    cell = load_cell(cell_file)
    assert cell.gripper.aperture == pytest.approx(20.0)
    assert cell.barriers.b1.response_time == pytest.approx(0.015)
    assert cell.skill.v_scan == pytest.approx(0.2)


def test_defaults_fill_what_the_cell_leaves_out(sample_text, tmp_path):
    text = mutate(sample_text, "  d_max: 60 mm", "  ")
    text = mutate(
        text,
        "  interrupts: {b1_begin: 21, b1_end: 22, b2_begin: 23, b2_end: 24, too_large: 25}\n",
        "",
    )
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    cell = load_cell(cell_file)
    # The longest safe rescan step: range_max 100 - jaw tips 30 ahead of B1 - cable radius 6.5.
    assert cell.d_max == pytest.approx(63.5)
    assert cell.skill.interrupts.b1_begin == 21


def alias_bomb(levels: int) -> str:
    """A few hundred bytes of YAML whose aliases stand for 10**levels values."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "content, fragment",
    [
        (alias_bomb(6), "its aliases (*name) expand to 1,234,"),
        (alias_bomb(12), "its aliases (*name) expand to 1,234,567,901,"),
        ("a: &a [1, *a]\n", "an alias refers to the value it is in"),
        ("robot: " + "[" * 5000 + "]" * 5000 + "\n", "not valid YAML: exceeded maximum nesting"),
        ("# " + "x" * 1_000_001 + "\n", "is 1,000,004 characters long; more than 1,000,000"),
    ],
    ids=["alias bomb", "alias bomb of 1e11", "recursive alias", "deep nesting", "too large"],
)
def test_yaml_that_would_eat_the_memory_is_refused(content, fragment, tmp_path, run_cli):
    # A 1.4 kB alias bomb grew `krlgen build` past 3 GB (issue 14).
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(content, encoding="utf-8")
    result = run_cli("build", cell_file, "-o", tmp_path / "KRC")
    assert exit_code_of(result) == 2, result.output
    assert f"{cell_file}:1:" in result.stderr and fragment in result.stderr
    assert not (tmp_path / "KRC").exists()


def test_a_stimulus_alias_bomb_is_refused_with_its_file(tmp_path, run_cli):
    program = tmp_path / "P.src"
    program.write_bytes(b"DEF P()\r\nEND\r\n")
    stimulus = tmp_path / "stimulus.yaml"
    stimulus.write_text(alias_bomb(12), encoding="utf-8")
    result = run_cli("run", program, "--stimulus", stimulus)
    assert exit_code_of(result) == 2, result.output
    assert f"{stimulus}:1:1: error: its aliases (*name) expand to" in result.stderr
