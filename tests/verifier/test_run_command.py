"""`krlgen run` from the command line: JSON report, stimulus files, exit codes."""

from __future__ import annotations

import json

import pytest

from support.cli import exit_code_of

PROG = "DEF PROG()\r\n  WAIT FOR $IN[4]\r\n  $OUT[2]=TRUE\r\n  COUNT=COUNT+1\r\nEND\r\n"
DAT = 'DEFDAT PROG\r\n  DECL INT COUNT=0\r\n  DECL CHAR NAME[8]\r\n  NAME[]="ABC"\r\nENDDAT\r\n'


def write(tmp_path, src=PROG, dat=DAT):
    (tmp_path / "PROG.src").write_text(src, newline="")
    (tmp_path / "PROG.dat").write_text(dat, newline="")
    return tmp_path / "PROG.src"


def test_json_report_has_status_globals_and_events(tmp_path, run_cli):
    prog = write(tmp_path)
    (tmp_path / "stim.yaml").write_text("- {at: 0.2, input: 4, value: true}\n")
    result = run_cli("run", prog, "--stimulus", tmp_path / "stim.yaml", "--json")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["status"] == "ok" and report["error"] is None
    assert report["globals"]["COUNT"] == 1 and report["globals"]["NAME"] == "ABC"
    assert 0.2 <= report["time_s"] <= 0.25
    kinds = [(e["kind"], e.get("index")) for e in report["events"]]
    assert ("input", 4) in kinds and ("output", 2) in kinds
    assert "trace" not in report


def test_trace_lists_the_lines_that_ran(tmp_path, run_cli):
    prog = write(tmp_path)
    (tmp_path / "stim.yaml").write_text("- {at: 0.0, input: 4, value: true}\n")
    result = run_cli("run", prog, "--stimulus", tmp_path / "stim.yaml", "--json", "--trace")
    lines = [t["line"] for t in json.loads(result.stdout)["trace"]]
    assert lines == [2, 3, 4]


@pytest.mark.parametrize(
    "header, args, where, message",
    [
        ("DEF PROG(_S:IN)\r\nEND\r\n", ["0.2"], "1:10", "the parameter _S of PROG has no type"),
        (
            "DEF PROG(V:IN)\r\n  REAL V\r\nEND\r\n",
            ["0.2", "0.1"],
            "1:1",
            "PROG takes 1 parameters, 2 given",
        ),
        (
            "DEF PROG(V:IN)\r\n  REAL V\r\nEND\r\n",
            ["TRUE"],
            "1:10",
            "V: a BOOL cannot be assigned to REAL",
        ),
    ],
    ids=["untyped parameter", "one argument too many", "wrong type"],
)
def test_an_argument_that_cannot_be_bound_is_named_at_the_def_line(
    tmp_path, run_cli, header, args, where, message
):
    # Before, such errors had no place: ":0: error: ..." (issue 14) or ": error: ...".
    prog = write(tmp_path, src=header)
    result = run_cli("run", prog, *[a for arg in args for a in ("--arg", arg)])
    assert result.exit_code == 1
    assert f"{prog}:{where}: error: {message}" in result.stderr.splitlines()


def test_runtime_error_exits_1_with_file_and_line(tmp_path, run_cli):
    prog = write(tmp_path, src="DEF PROG()\r\n  COUNT=COUNT/0\r\nEND\r\n")
    result = run_cli("run", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:3: error: Division by 0 (message 1441)" in result.stderr


def test_until_ends_a_waiting_program(tmp_path, run_cli):
    prog = write(tmp_path)
    result = run_cli("run", prog, "--until", "0.3", "--json")
    report = json.loads(result.stdout)
    assert result.exit_code == 1 and "still running after 0.3 s" in report["error"]["message"]


def test_human_output_reports_changed_data(tmp_path, run_cli):
    prog = write(tmp_path, src="DEF PROG()\r\n  COUNT=5\r\nEND\r\n")
    result = run_cli("run", prog)
    assert result.exit_code == 0
    assert "data-list variables the run changed (not written back into the files):" in result.stdout
    assert "  PROG.COUNT = 5\n" in result.stdout


def test_bad_stimulus_is_refused_with_its_line(tmp_path, run_cli):
    prog = write(tmp_path)
    (tmp_path / "stim.yaml").write_text(
        "- {at: 0.2, input: 4, value: true}\n- {at: -1, input: 4, value: false}\n"
    )
    result = run_cli("run", prog, "--stimulus", tmp_path / "stim.yaml")
    assert result.exit_code == 2
    assert "stim.yaml:2:" in result.stderr and "[1].at: must be a finite time in s" in result.stderr


def test_a_stimulus_time_too_large_for_a_real_is_refused_not_a_traceback(tmp_path, run_cli):
    prog = write(tmp_path)
    (tmp_path / "stim.yaml").write_text("- {at: 1" + "0" * 400 + ", input: 4, value: true}\n")
    result = run_cli("run", prog, "--stimulus", tmp_path / "stim.yaml", catch_exceptions=True)
    assert exit_code_of(result) == 2
    assert "stim.yaml:1:" in result.stderr and "(401 characters)" in result.stderr


def test_a_stimulus_file_stops_and_starts_the_program_as_the_operator(tmp_path, run_cli):
    src = "DEF PROG()\r\n  WAIT FOR $IN[4]\r\n  COUNT=1\r\nEND\r\n"
    prog = write(tmp_path, src=src)
    (tmp_path / "stim.yaml").write_text(
        "- {at: 0.5, input: 4, value: true}\n"
        "- {at: 0.2, operator: stop}\n"
        "- {at: 1.2, operator: start}\n"
    )
    result = run_cli("run", prog, "--stimulus", tmp_path / "stim.yaml", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    # the input came at 0.5 s, but the program was held until the start at 1.2 s
    assert report["time_s"] == pytest.approx(1.2, abs=0.013)
    kinds = [e["kind"] for e in report["events"]]
    assert kinds.count("operator_stop") == kinds.count("operator_start") == 1


def test_syntax_error_in_the_folder_is_bad_input(tmp_path, run_cli):
    prog = write(tmp_path, src="DEF PROG()\r\n  IF TRUE\r\nEND\r\n")
    result = run_cli("run", prog)
    assert result.exit_code == 2 and "expected THEN" in result.stderr


def test_arguments_reach_the_routines_parameters(tmp_path, run_cli):
    src = "DEF PROG(A:IN, B:IN)\r\n  REAL A\r\n  INT B\r\n  COUNT=A*B\r\nEND\r\n"
    prog = write(tmp_path, src=src)
    result = run_cli("run", prog, "--arg", "2.5", "--arg", "4", "--json")
    assert json.loads(result.stdout)["globals"]["COUNT"] == 10
