"""Fault injection: each fault of the physical cell, one seeded trial of the sample cell's program,
ends in the result the fault demands and the physical outcome that goes with it; `--faults all`
judges them all and fails on a silent failure."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import verifier.experiments.fault_runs
from krlgen.cli import main
from krlgen.generate.render import render_skill
from krlgen.model.cell import FAULT_NAMES, load_cell
from support import SAMPLES, mutate
from verifier.experiments.fault_runs import judge
from verifier.trial.faults import Fault, faults_for
from verifier.trial.verdict import Verdict
from verifier.trial.verify import trial

CELL = load_cell(SAMPLES / "cell.yaml")
SEED = 1
B1_BEGIN, B2_BEGIN = CELL.skill.interrupts.b1_begin, CELL.skill.interrupts.b2_begin
B1_END, TOO_LARGE = CELL.skill.interrupts.b1_end, CELL.skill.interrupts.too_large
FIRST_SCAN_S = CELL.skill.max_scan_length / 1000 / CELL.skill.v_scan


def program_of(cell, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for rel, data in render_skill(cell, "cell.yaml").items():
        (folder / Path(rel).name).write_bytes(data)
    return folder


@pytest.fixture(scope="module")
def program(tmp_path_factory) -> Path:
    return program_of(CELL, tmp_path_factory.mktemp("program"))


def with_fault(program: Path, name: str, extra: tuple[Fault, ...] = (), cell=CELL):
    """One trial of the sample program with the fault `name`; the verdict and the judgement."""
    faults = faults_for(cell, (name,))
    verdict = trial(cell, program, SEED, faults=faults + extra)
    return verdict, judge(faults, verdict, cell)


def times(verdict, kind: str, **match) -> list[float]:
    return [
        e["t"]
        for e in verdict.events
        if e["kind"] == kind and all(e.get(k) == v for k, v in match.items())
    ]


def test_a_dead_b1_ends_in_nothing_found_after_every_rescan(program):
    verdict, (handled, _) = with_fault(program, "b1_dead")
    assert verdict.program_result_name == "RES_NOTHING" and verdict.outcome == "U"
    assert times(verdict, "interrupt", number=B1_BEGIN) == []
    # Three scans of 300 mm at 0.2 m/s and the two steps between them.
    assert verdict.cycle_time_s > 3 * CELL.skill.max_scan_length / 1000 / CELL.skill.v_scan
    assert handled


def test_b1_stuck_on_blocks_the_scan_before_it_starts(program):
    verdict, (handled, _) = with_fault(program, "b1_stuck_on")
    assert verdict.program_result_name == "RES_BLOCKED" and verdict.outcome == "U"
    assert times(verdict, "interrupt") == [] and verdict.cycle_time_s < 1.0
    assert handled


def test_a_dead_b2_ends_in_grasp_failed(program):
    verdict, (handled, _) = with_fault(program, "b2_dead")
    assert verdict.program_result_name == "RES_GRASP_FAILED" and verdict.outcome == "U"
    assert times(verdict, "input", index=CELL.io.b2_in) == []
    assert times(verdict, "output", index=CELL.io.gripper_close_out, value=True) == []
    assert handled


def test_b2_stuck_on_blocks_the_feed_after_the_scan(program):
    verdict, (handled, _) = with_fault(program, "b2_stuck_on")
    assert verdict.program_result_name == "RES_BLOCKED" and verdict.outcome == "U"
    assert len(times(verdict, "interrupt", number=B1_BEGIN)) == 1  # the scan found the cable
    assert times(verdict, "interrupt", number=B2_BEGIN) == []
    assert handled


def test_a_stuck_valve_is_a_gripper_fault_when_the_jaws_report_back(program):
    verdict, (handled, _) = with_fault(program, "valve_stuck")
    assert verdict.program_result_name == "RES_GRIPPER_FAULT" and verdict.outcome == "U"
    assert times(verdict, "output", index=CELL.io.gripper_close_out, value=True)  # it tried
    assert times(verdict, "input", index=CELL.io.gripper_closed_in) == []  # never confirmed
    assert handled


def test_a_stuck_valve_without_feedback_inputs_is_a_silent_failure(tmp_path):
    io = CELL.io.model_copy(update={"gripper_opened_in": None, "gripper_closed_in": None})
    blind = CELL.model_copy(update={"io": io})
    verdict, (handled, why) = with_fault(program_of(blind, tmp_path), "valve_stuck", cell=blind)
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "U"
    assert verdict.silent_failure and not handled
    assert "SILENT FAILURE" in why and "io.gripper_closed_in" in why


def test_no_cable_ends_in_nothing_found(program):
    verdict, (handled, _) = with_fault(program, "no_cable")
    assert verdict.program_result_name == "RES_NOTHING" and verdict.outcome == "U"
    assert verdict.why == "the cable is not between the jaws" and handled


def test_a_cable_too_thick_ends_in_object_too_large(program):
    verdict, (handled, _) = with_fault(program, "cable_too_thick")
    assert CELL.thick_cable == pytest.approx(1.5 * CELL.gripper.aperture)
    assert verdict.program_result_name == "RES_TOO_LARGE" and verdict.outcome == "U"
    assert times(verdict, "interrupt", number=B2_BEGIN) == []  # never fed
    assert verdict.max_contact_force_n == 0.0 and handled


def test_a_displaced_fixture_is_found_by_a_rescan(program):
    verdict, (handled, _) = with_fault(program, "fixture_displaced")
    assert verdict.program_result_name == "RES_OK" and verdict.outcome in ("S", "f")
    # 60 mm farther than B1's range along xi: the first scan passes it unseen.
    first_scan_s = CELL.skill.max_scan_length / 1000 / CELL.skill.v_scan
    assert times(verdict, "interrupt", number=B1_BEGIN)[0] > first_scan_s
    assert handled


def test_a_delayed_detection_shifts_every_edge_by_its_ticks(program):
    plain = trial(CELL, program, SEED)
    verdict, (handled, _) = with_fault(program, "detection_delayed")
    delay = CELL.faults.detection_delayed.ticks * 0.012
    first = times(verdict, "interrupt", number=B1_BEGIN)[0]
    assert first - times(plain, "interrupt", number=B1_BEGIN)[0] == pytest.approx(delay, abs=1e-6)
    assert verdict.agrees and not verdict.silent_failure and handled


class CableProbe(Fault):
    """Records where the cable crosses the grasp height, along eta, every tick."""

    def __init__(self):
        self.eta_mm: list[float] = []

    def attach(self, controller, sim) -> None:
        def record(c) -> None:
            xy = sim.cable_at(CELL.skill.start.z)
            if xy is not None and c.time_s < 1.0:
                self.eta_mm.append(xy[0] * CELL.eta[0] + xy[1] * CELL.eta[1])

        controller.tick_hooks.append(record)


def test_a_swinging_cable_swings_about_its_amplitude_and_the_program_says_what_happened(program):
    probe = CableProbe()
    verdict, (handled, _) = with_fault(program, "cable_swings", (probe,))
    swing = (max(probe.eta_mm) - min(probe.eta_mm)) / 2
    amplitude = CELL.faults.cable_swings.amplitude
    assert 0.6 * amplitude < swing < 1.1 * amplitude  # before the gripper reaches it
    assert verdict.agrees and not verdict.silent_failure and handled


def test_b1_latched_on_trips_the_too_large_guard_during_the_scan(program):
    verdict, (handled, _) = with_fault(program, "b1_latches_on")
    assert verdict.program_result_name == "RES_TOO_LARGE" and verdict.outcome == "U"
    (begin,) = times(verdict, "interrupt", number=B1_BEGIN)
    (guard,) = times(verdict, "interrupt", number=TOO_LARGE)
    assert times(verdict, "interrupt", number=B1_END) == []
    # The guard's time: DS_MAX and one cycle's latch at v_S, and the margin for detection, to a
    # tick or two.
    latch_mm = CELL.skill.v_scan * 1000 * 0.012
    travel_mm = CELL.skill.delta_s_max + latch_mm
    guard_s = travel_mm / 1000 / CELL.skill.v_scan + CELL.guard_margin("B1")
    assert guard - begin == pytest.approx(guard_s, abs=0.025)
    assert handled


def test_a_cable_at_the_scan_end_is_measured_again_past_the_end_and_picked(program):
    # The scan ends with B1 on, within DS_MAX of its first edge: too little to call it too
    # large. SCAN_END goes back over it and measures it at V_CONFIRM past the end (issue 13).
    verdict, (handled, _) = with_fault(program, "cable_at_scan_end")
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
    first, again = times(verdict, "interrupt", number=B1_BEGIN)
    assert first > FIRST_SCAN_S  # in the last of the scan (it started after the open)
    (end,) = times(verdict, "interrupt", number=B1_END)
    assert first < again < end  # only the second pass saw the second edge
    assert times(verdict, "interrupt", number=TOO_LARGE) == []
    assert verdict.tries == 1
    assert handled


def test_a_flicker_of_b1_is_ignored_and_the_cable_picked_in_one_try(program):
    # One cycle's pulse before the cable (2.4 mm at 0.2 m/s), shorter than DS_FLICKER, a
    # quarter of the cable's 13 mm: the old skill stopped on it, fed to nowhere and needed a
    # retry (issue 13).
    verdict, (handled, _) = with_fault(program, "b1_flickers")
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
    assert verdict.tries == 1
    flicker, cable = times(verdict, "interrupt", number=B1_BEGIN)
    assert flicker < cable
    assert len(times(verdict, "interrupt", number=B1_END)) == 2
    brakes = [e["t"] for e in verdict.events if e["kind"] == "brake"]
    assert brakes and brakes[0] > cable  # no stop at the flicker
    assert handled


def test_a_cable_whose_only_pulse_is_as_short_as_a_flicker_is_still_picked(program):
    # A marginal, noisy B1 (parameters drawn once from the model's uncertainty): in this trial
    # (trial_seed(1, 0, 4), the first of 24 whose pulse is one cycle long) the cable's only
    # pulse is one cycle long. Discarded as a flicker, the skill found nothing (RES_NOTHING);
    # kept as a candidate, it is taken when the line ends.
    from verifier.experiments.sweep import cell_with

    marginal = {
        "simulation.b1.colour_spread": 0.11731522081101876,
        "simulation.b1.gain_black_tape": 0.9635306631541753,
        "simulation.b1.hysteresis": 0.1378452870150203,
        "simulation.b1.noise": 0.09355688649498722,
        "simulation.b1.pulse_period": 0.003480475578940222,
        "simulation.b1.remission_black_tape": 0.47417700997114703,
        "simulation.b1.spot_diameter_far": 17.499337177541474,
        "simulation.input_delay": 0.0017439685505752952,
        "simulation.jaw_friction": 1.2283511056021292,
    }
    verdict = trial(cell_with(CELL, marginal), program, 877150602, until_s=30.0)
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
    (begin,) = times(verdict, "interrupt", number=B1_BEGIN)
    (end,) = times(verdict, "interrupt", number=B1_END)
    assert end - begin < 0.013  # one cycle: 2.4 mm at 0.2 m/s, below DS_FLICKER


@pytest.mark.slow
@pytest.mark.parametrize("k", [11, 24, 92])
def test_a_cable_the_fast_scan_missed_is_found_by_a_slow_pass_before_the_step(tmp_path, k):
    # E1 at 0.8 m/s, trial k: the program misses the cable in the first scan (B1's pulse on
    # black tape is shorter than the 12 ms cycle and falls between two of them).
    # Stepping d_max closer on that silence brings the jaw tips past the cable, which the next
    # scan sweeps into: the paper's skill (skill.recheck_empty_scan false) does not pick it up.
    # The default skill scans the line again at V_CONFIRM before the step, and finds it there.
    from verifier.experiments.sweep import cell_with, trial_seed

    seed = trial_seed(1, 3, k)
    papers = cell_with(CELL, {"skill.v_scan": 0.8, "skill.recheck_empty_scan": False})
    before = trial(papers, program_of(papers, tmp_path / "paper"), seed, until_s=30.0)
    # The jaws drag the cable along (too large) or push it out of their reach (grasp failed).
    assert before.outcome == "U"
    assert before.program_result_name in ("RES_TOO_LARGE", "RES_GRASP_FAILED")

    fast = cell_with(CELL, {"skill.v_scan": 0.8})
    verdict = trial(fast, program_of(fast, tmp_path / "default"), seed, until_s=30.0)
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
    assert verdict.tries == 1
    (begin,) = times(verdict, "interrupt", number=B1_BEGIN)
    first_scan_s = CELL.skill.max_scan_length / 1000 / 0.8
    assert begin > first_scan_s  # not in the first, fast scan: in the slow pass of that line


def test_slow_jaws_are_waited_for_not_called_a_gripper_fault(program):
    # Four times slower, the closed switch comes after GRIP_TIME: the program waits up to
    # GRIP_WAIT more for it (issue 13).
    verdict, (handled, _) = with_fault(program, "gripper_slow")
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
    (close,) = times(verdict, "output", index=CELL.io.gripper_close_out, value=True)
    (closed,) = times(verdict, "input", index=CELL.io.gripper_closed_in, value=True)
    assert closed - close > CELL.gripper.closing_time
    assert handled


def test_a_valve_sticking_shut_at_the_first_close_fails_the_open_before_the_retry(program):
    verdict, (handled, _) = with_fault(program, "valve_sticks_shut")
    assert verdict.program_result_name == "RES_GRIPPER_FAULT" and verdict.outcome == "U"
    assert len(times(verdict, "output", index=CELL.io.gripper_close_out, value=True)) == 1
    # Step 1, then the open before the retry, which the spool does not let through.
    assert len(times(verdict, "output", index=CELL.io.gripper_open_out, value=True)) == 2
    assert len(times(verdict, "interrupt", number=B1_BEGIN)) == 1  # no second try
    assert verdict.max_contact_force_n == 0.0  # the flicker stopped the feed short of the cable
    assert handled


def test_a_valve_sticking_at_the_last_tries_close_fails_the_final_open(program):
    verdict, (handled, _) = with_fault(program, "valve_sticks_late")
    assert verdict.program_result_name == "RES_GRIPPER_FAULT" and verdict.outcome == "U"
    closes = times(verdict, "output", index=CELL.io.gripper_close_out, value=True)
    opens = times(verdict, "output", index=CELL.io.gripper_open_out, value=True)
    assert len(closes) == CELL.skill.retries + 1  # every try closed on nothing
    assert len(opens) == CELL.skill.retries + 2 and opens[-1] > closes[-1]  # and the final open
    assert handled


def test_a_dead_open_switch_is_a_gripper_fault_before_the_robot_moves(program):
    verdict, (handled, _) = with_fault(program, "opened_switch_dead")
    assert verdict.program_result_name == "RES_GRIPPER_FAULT" and verdict.outcome == "U"
    assert times(verdict, "input", index=CELL.io.gripper_opened_in) == []
    assert times(verdict, "motion_start") == [] and handled


def test_a_bad_velocity_is_refused_before_anything_moves(program):
    verdict, (handled, _) = with_fault(program, "bad_velocity")
    assert CELL.faults.bad_velocity.v_scan == 3.0
    assert verdict.program_result_name == "RES_BAD_PARAM" and verdict.outcome == "U"
    assert times(verdict, "motion_start") == [] and times(verdict, "output") == []
    assert handled


def test_a_fault_that_keeps_the_robot_still_is_not_handled_when_the_robot_moved():
    moved = Verdict(
        outcome="U",
        why="the cable is not between the jaws",
        program_result=6,
        program_result_name="RES_BAD_PARAM",
        agrees=True,
        silent_failure=False,
        cycle_time_s=1.0,
        grasp_error_mm=None,
        max_contact_force_n=0.0,
        seed=SEED,
        events=[{"t": 0.168, "kind": "motion_start", "file": "PICK_DLO.src", "line": 1}],
    )
    handled, why = judge(faults_for(CELL, ("bad_velocity",)), moved, CELL)
    assert not handled and why == "RES_BAD_PARAM, but the robot moved (at 0.168 s): it must stay"


def test_without_an_open_feedback_the_open_faults_demand_no_result():
    io = CELL.io.model_copy(update={"gripper_opened_in": None})
    blind = CELL.model_copy(update={"io": io})
    for name in ("opened_switch_dead", "valve_sticks_shut", "valve_sticks_late"):
        (fault,) = faults_for(blind, (name,))
        assert fault.expected == {} and not fault.robot_stays, name
        assert "io.gripper_opened_in" in fault.what, name


# --- the command line ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("tree") / "KRC"
    result = CliRunner().invoke(main, ["build", str(SAMPLES / "cell.yaml"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def verify(*args):
    return CliRunner().invoke(main, ["verify", *map(str, args)], catch_exceptions=False)


@pytest.fixture(scope="module")
def every_fault(built):
    """`--faults all --coverage` on the sample cell, run once for the tests that read it."""
    return verify(built, "--faults", "all", "--seed", SEED, "--coverage")


@pytest.mark.slow
def test_faults_all_prints_one_line_per_fault_and_exits_1_while_one_breaks_a_property(
    every_fault,
):
    result = every_fault
    lines = result.stdout.splitlines()
    # every fault is handled, but today some break a safety property (issue 29 fixes the
    # skill): the summary names them and the command exits 1
    n = len(FAULT_NAMES)
    assert f"{n} of {n} faults handled as the skill's error handling demands" in lines
    (broke,) = [line for line in lines if " broke a safety property: " in line]
    named = broke.split(": ")[1].split(", ")
    assert broke.startswith(f"{len(named)} broke") and set(named) <= set(FAULT_NAMES)
    assert result.exit_code == 1, result.output
    lines = [line for line in lines if "safety properties broken" not in line]
    assert lines[0].split()[:4] == ["fault", "program", "result", "outcome"]
    rows = {line.split()[0]: line.split() for line in lines[1 : 1 + len(FAULT_NAMES)]}
    assert list(rows) == list(FAULT_NAMES)
    assert rows["b1_dead"][1:4] == ["RES_NOTHING", "U", "yes"]
    assert rows["valve_stuck"][1:4] == ["RES_GRIPPER_FAULT", "U", "yes"]
    assert rows["bad_velocity"][1:4] == ["RES_BAD_PARAM", "U", "yes"]
    assert f"{len(FAULT_NAMES)} of {len(FAULT_NAMES)} faults handled" in result.stdout


@pytest.mark.slow
def test_faults_all_reaches_every_line_of_the_skill_and_its_error_handling(every_fault, built):
    # Every executable line of PICK_DLO.src, each branch of the error handling included, runs
    # in one fault's trial or another (the faults that pick the cable run the happy path), but
    # what only a slow or doubtful motion reaches: the too-large check's confirming pass (no
    # fault gives B1 a pulse the latch cannot judge at the sample's 0.2 m/s), and the guard
    # looking again when the robot went slower than planned (T1, 0 % override), and a cable
    # at the scan's end that is gone when measured again (it would have to swing away), and the
    # slow pass over an empty line (only above V_CONFIRM).
    # test_pick_program runs the first two: at 0.6 m/s, in T1 at 0.8 m/s, at 0 %.
    lines = every_fault.stdout.splitlines()
    summary = next(line for line in lines if line.startswith("coverage over"))
    assert summary.startswith(f"coverage over {len(FAULT_NAMES)} runs:")
    src = (built / "R1" / "Program" / "PICK_DLO.src").read_text(encoding="latin-1").splitlines()

    def body(first: str, last: str) -> range:
        start = next(n for n, text in enumerate(src, 1) if text.strip().startswith(first))
        end = next(n for n, text in enumerate(src, 1) if n > start and text.strip() == last)
        return range(start + 1, end)

    start = next(n for n, text in enumerate(src, 1) if text.startswith("DEF CONFIRM_SIZE("))
    end = next(n for n, text in enumerate(src, 1) if n > start and text == "END")
    call = next(n for n, text in enumerate(src, 1) if "CONFIRM_SIZE(RES)" in text)
    slow = [*body("IF (V_GUARD<0.001) THEN", "ENDIF"), *body("IF (TRAVEL<DS_MAX", "ENDIF")]
    scan_end = next(n for n, text in enumerate(src, 1) if text.startswith("DEF SCAN_END("))
    gone = next(n for n, text in enumerate(src, 1) if n > scan_end and "RES=RES_TOO_LARGE" in text)
    slow.append(gone)
    # A cable whose only pulse is as short as a flicker: a marginal B1, which
    # test_a_cable_whose_only_pulse_is_as_short_as_a_flicker_is_still_picked runs.
    slow += body("IF (NOT HAS_BEGIN) AND HAS_CAND THEN", "ENDIF")
    # The slow pass over a line the scan saw empty: only above V_CONFIRM (0.208 m/s), which
    # test_a_cable_the_fast_scan_missed_is_found_by_a_slow_pass_before_the_step runs at 0.8.
    slow += body("IF (RES==RES_NOTHING) AND (V_LINE>V_CONFIRM) THEN", "ENDIF")
    not_run = [int(line.split(":")[1]) for line in lines if "not run:" in line]
    assert not_run and all(start < n < end or n in (call, *slow) for n in not_run), "\n".join(
        line for line in lines if "not run" in line
    )


def test_faults_all_fails_on_a_silent_failure(tmp_path, monkeypatch, sample_text):
    monkeypatch.setattr(
        verifier.experiments.fault_runs, "FAULT_NAMES", ("b1_stuck_on", "valve_stuck")
    )
    cell_file = tmp_path / "cell.yaml"
    text = mutate(sample_text, "  gripper_opened_in: 11", "  # no feedback")
    cell_file.write_text(mutate(text, "  gripper_closed_in: 12", "  # none"), encoding="utf-8")
    assert CliRunner().invoke(main, ["build", str(cell_file), "-o", str(tmp_path)]).exit_code == 0
    result = verify(tmp_path, "--faults", "all", "--json")
    rows = json.loads(result.stdout)
    assert result.exit_code == 1
    assert [(r["fault"], r["handled"]) for r in rows] == [
        ("b1_stuck_on", True),
        ("valve_stuck", False),
    ]
    assert rows[1]["silent_failure"] and rows[1]["program_result_name"] == "RES_OK"


def test_one_fault_from_the_command_line_is_judged_by_its_handling(built):
    result = verify(built, "--fault", "B1-stuck-on", "--json")
    report = json.loads(result.stdout)
    assert result.exit_code == 0  # U, but handled as the fault demands
    assert report["outcome"] == "U" and report["program_result"] == 5
    assert report["faults"]["names"] == ["b1_stuck_on"] and report["faults"]["handled"]


def test_a_sweep_injects_the_fault_into_every_trial(built):
    result = verify(built, "--fault", "b1_stuck_on", "--trials", 2, "--jobs", 2, "--json")
    assert result.exit_code == 0
    (condition,) = json.loads(result.stdout)["conditions"]
    assert condition["counts"] == {"S": 0, "f": 0, "U": 2}
    assert "every trial has the faults b1_stuck_on injected" in result.stderr


def test_the_cell_files_active_faults_are_injected_by_a_plain_verify(tmp_path, sample_text):
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(sample_text + "faults:\n  active: [b2_stuck_on]\n", encoding="utf-8")
    assert CliRunner().invoke(main, ["build", str(cell_file), "-o", str(tmp_path)]).exit_code == 0
    result = verify(tmp_path, "--seed", SEED)
    assert "PICK_RESULT = 5 (RES_BLOCKED)" in result.stdout
    assert "handled: yes, B2 saw an object already when the feed began" in result.stdout
    assert result.exit_code == 0


def test_an_unknown_fault_is_refused_with_the_list_of_faults(built):
    result = verify(built, "--fault", "b3_dead")
    assert result.exit_code == 2
    assert "'b3_dead' is no fault; the faults are b1_dead, b1_stuck_on" in result.stderr


def test_a_bad_value_in_the_faults_section_names_its_file_and_line(built, tmp_path, sample_text):
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(sample_text + "faults:\n  detection_delayed: {ticks: 99}\n", "utf-8")
    result = verify(built, "--cell", cell_file, "--faults", "all")
    line = len(sample_text.splitlines()) + 2
    assert result.exit_code == 2
    assert f"{cell_file}:{line}:" in result.stderr
    assert "error: faults.detection_delayed.ticks: input should be less than or equal to 50" in (
        result.stderr
    )


@pytest.mark.parametrize(
    "name, kind, match",
    [
        ("operator_stop_scan", "interrupt", {"number": B1_BEGIN}),
        ("operator_stop_feed", "interrupt", {"number": CELL.skill.interrupts.b2_begin}),
        ("operator_stop_close", "output", {"index": CELL.io.gripper_close_out, "value": True}),
    ],
)
def test_an_operator_stop_at_each_moment_of_the_skill_changes_nothing_it_does(
    program, name, kind, match
):
    verdict, (handled, why) = with_fault(program, name)
    (moment,) = times(verdict, kind, **match)[:1]
    (stop,) = times(verdict, "operator_stop")
    (start,) = times(verdict, "operator_start")
    assert stop == pytest.approx(moment + 0.012, abs=0.013)  # one tick after the moment
    assert start - stop == pytest.approx(1.0, abs=0.013)
    assert handled, why
    assert verdict.program_result_name == "RES_OK" and verdict.outcome == "S"
