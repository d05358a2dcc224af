"""KRL line coverage: executable lines, counts over runs, the gcov-like listing, `--coverage`."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from support import SAMPLES
from support.krl_runs import run_text
from verifier.controller.krc import Controller
from verifier.krl.program_tree import load_tree
from verifier.trial.coverage import (
    coverage_of,
    executable_lines,
    lines_by_file,
    listing,
    merge,
    runs_counted,
    same_program,
    summary,
)

DAT = "DEFDAT PROG\n  DECL INT N=0\n  DECL INT K=0\n  DECL INT HITS=0\nENDDAT\n"
# Line numbers matter: the tests below name them.
SRC = """DEF PROG()
  ;a comment
  DECL INT I
  INTERRUPT DECL 21 WHEN $IN[5]==TRUE DO ON_A()
  INTERRUPT ON 21
  FOR I=1 TO 3
    N=N+I
  ENDFOR
  IF N>100 THEN
    K=1
  ELSE
    K=TWICE(N)
  ENDIF
  LOOP
    EXIT
  ENDLOOP
DONE:
  WAIT SEC 0.3
END

DEF ON_A()
  HITS=HITS+1
END

DEFFCT INT TWICE(X:IN)
  INT X
  RETURN(2*X)
ENDFCT
"""
EXECUTABLE = {4, 5, 6, 7, 9, 10, 12, 14, 15, 18, 22, 27}


def run(tmp_path, inputs=(), coverage=True):
    controller, result = run_text(tmp_path, SRC, DAT, inputs=inputs, coverage=coverage)
    assert result.status == "ok", result.error and result.error.text
    return controller


def counts(tmp_path, inputs=()) -> dict[int, int]:
    return lines_by_file(run(tmp_path, inputs).lines_run)["PROG.src"]


def test_executable_lines_are_statements_not_declarations_block_ends_or_labels(tmp_path):
    run(tmp_path)
    assert executable_lines(load_tree([tmp_path])) == {"PROG.src": EXECUTABLE}


def test_counts_follow_the_branches_taken(tmp_path):
    lines = counts(tmp_path)
    assert lines[6] == 1 and lines[7] == 3  # the FOR once, its body per pass
    assert 10 not in lines and lines[12] == 1  # ELSE taken
    assert lines[27] == 1  # the function called in the expression
    assert lines[14] == 1 and lines[15] == 1


def test_an_interrupt_handler_line_counts_only_when_it_fired(tmp_path):
    assert 22 not in counts(tmp_path)
    assert counts(tmp_path, inputs=[(0.1, 5, True)])[22] == 1


def test_without_coverage_the_controller_records_no_lines(tmp_path):
    assert run(tmp_path, coverage=False).lines_run is None
    assert Controller(load_tree([tmp_path])).lines_run is None


def test_merge_adds_the_counts_of_runs_and_skips_runs_without_coverage(tmp_path):
    quiet = {"PROG.src": counts(tmp_path)}
    fired = {"PROG.src": counts(tmp_path, inputs=[(0.1, 5, True)])}
    merged = merge([quiet, None, fired])["PROG.src"]
    assert merged[7] == 6 and merged[22] == 1 and 10 not in merged
    assert merge([{"PROG.src": [7, 9]}, {"PROG.src": {7: 2}}]) == {"PROG.src": {7: 3, 9: 1}}


def test_merge_takes_the_verdicts_of_fault_trials_and_skips_crashed_ones():
    # The shapes of verifier.trial.faults' FaultTrial and a Verdict: only their attributes matter.
    fault = SimpleNamespace(verdict=SimpleNamespace(lines_run={"PROG.src": {7: 1}}))
    crashed = SimpleNamespace(verdict=None)
    trials = [fault, crashed, SimpleNamespace(lines_run={"PROG.src": {7: 2, 9: 1}})]
    assert merge(trials) == {"PROG.src": {7: 3, 9: 1}}
    assert runs_counted(trials) == 2


def test_the_listing_marks_counts_lines_never_run_and_lines_not_executable(tmp_path):
    lines_run = {"PROG.src": counts(tmp_path)}
    (file,) = coverage_of(load_tree([tmp_path]), lines_run)
    lines = listing(file, runs=1).splitlines()
    assert lines[:3] == [
        "        -:    0:Source:PROG.src",
        "        -:    0:Runs:1",
        "        -:    0:Lines:10/12 lines run (83.3 %)",
    ]
    body = lines[3:]
    assert len(body) == SRC.count("\n")
    assert body[6] == "        3:    7:    N=N+I"
    assert body[9] == "    #####:   10:    K=1"
    assert body[7] == "        -:    8:  ENDFOR"
    assert body[2] == "        -:    3:  DECL INT I"
    assert file.not_run == [10, 22]


def test_the_summary_gives_percentages_and_each_line_not_run(tmp_path):
    lines_run = {"PROG.src": counts(tmp_path)}
    (file,) = coverage_of(load_tree([tmp_path]), lines_run)
    lines = summary([file], runs=2)
    assert lines[0] == "coverage over 2 runs: 10/12 lines run (83.3 %)"
    assert lines[1] == "  PROG.src: 10/12 lines run (83.3 %)"
    assert lines[2:] == [
        f"{file.path}:10: not run: K=1",
        f"{file.path}:22: not run: HITS=HITS+1",
    ]


def test_same_program_compares_the_code_files_byte_for_byte(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for folder, tail in ((a, ""), (b, "")):
        folder.mkdir()
        (folder / "PROG.src").write_text(SRC + tail)
        (folder / "PROG.dat").write_text(DAT)
    (b / "PROG.dat").write_text(DAT.replace("N=0", "N=1"))
    assert same_program(a, b)
    (b / "PROG.src").write_text(SRC + ";edited\n")
    assert not same_program(a, b)


# ---------------------------------------------------------------- the command line


@pytest.fixture
def built(tmp_path, run_cli):
    out = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", out).exit_code == 0
    return out


def lines_with(text: str, statement: str) -> list[int]:
    """The numbers of the lines whose statement is `statement`."""
    return [n for n, line in enumerate(text.splitlines(), 1) if line.strip() == statement]


def test_verify_coverage_runs_the_happy_path_not_the_error_handling(built, run_cli, tmp_path):
    src = (built / "R1" / "Program" / "PICK_DLO.src").read_text()
    report = tmp_path / "report"
    result = run_cli("verify", built, "--seed", "1", "--coverage", "--json", "--report", report)
    out = json.loads(result.stdout)
    assert result.exit_code == 0 and out["outcome"] == "S" and "lines_run" not in out
    cov = out["coverage"]["files"]["PICK_DLO.src"]
    assert out["coverage"]["runs"] == 1 and 0 < cov["run"] < cov["lines"]
    ran = {int(n) for n in cov["counts"]}
    for happy in ("GRIPPER_CLOSE(RES)", "LIN P_GRIP", "PICK_RESULT=RES", "RESUME"):
        assert set(lines_with(src, happy)) & ran, happy
    too_large = lines_with(src, "RETURN(RES_TOO_LARGE)")
    grasp_failed = lines_with(src, "RES=RES_GRASP_FAILED")
    errors = too_large + grasp_failed
    assert len(too_large) >= 3 and len(grasp_failed) >= 2 and set(errors) <= set(cov["not_run"])
    listed = (report / "coverage" / "PICK_DLO.src.txt").read_text().splitlines()
    for n in errors:
        assert listed[n + 2].startswith("    #####:")  # three header lines first
    (grip,) = lines_with(src, "LIN P_GRIP")
    assert listed[grip + 2] == f"        1:{grip:>5}:    LIN P_GRIP"


def test_verify_coverage_prints_a_summary_and_the_lines_not_run(built, run_cli):
    src = (built / "R1" / "Program" / "PICK_DLO.src").read_text()
    result = run_cli("verify", built, "--seed", "1", "--coverage")
    assert "\ncoverage over 1 run: " in result.stdout
    assert "\n  PICK_DLO.src: " in result.stdout and " lines run (" in result.stdout
    bad_param = lines_with(src, "PICK_RESULT=RES_BAD_PARAM")[0]
    program = built / "R1" / "Program" / "PICK_DLO.src"
    assert f"{program}:{bad_param}: not run: PICK_RESULT=RES_BAD_PARAM\n" in result.stdout
    assert "not run: GRIPPER_CLOSE(RES)" not in result.stdout


def test_sweep_coverage_is_the_same_for_one_and_two_jobs(built, run_cli):
    args = ["verify", built, "--trials", "2", "--seed", "3", "--coverage", "--json"]
    one = json.loads(run_cli(*args, "--jobs", "1").stdout)
    two = json.loads(run_cli(*args, "--jobs", "2").stdout)
    assert one["coverage"] == two["coverage"]
    cov = one["coverage"]
    assert cov["runs"] == 2
    src = (built / "R1" / "Program" / "PICK_DLO.src").read_text()
    first = lines_with(src, "PICK_RESULT=RES_RUNNING")[0]
    assert cov["files"]["PICK_DLO.src"]["counts"][str(first)] == 2  # once per trial
