"""`krlgen verify` from the command line: one seeded trial of what `krlgen build` wrote."""

from __future__ import annotations

import json

import pytest

from support import SAMPLES
from support.cli import exit_code_of


@pytest.fixture
def built(tmp_path, run_cli):
    out = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", out).exit_code == 0
    return out


def test_verify_of_the_sample_cell_picks_the_cable(built, run_cli):
    result = run_cli("verify", built, "--seed", "1", "--json")
    report = json.loads(result.stdout)
    assert result.exit_code == 0, report
    assert report["outcome"] == "S" and report["program_result"] == 1
    assert report["agrees"] is True and report["silent_failure"] is False
    assert report["seed"] == 1 and 1.5 < report["cycle_time_s"] < 10
    assert abs(report["grasp_error_mm"]["eta"]) < 10 and abs(report["grasp_error_mm"]["xi"]) < 10
    assert any(e["kind"] == "interrupt" for e in report["events"])


def test_the_same_seed_gives_the_same_verdict(built, run_cli):
    first = json.loads(run_cli("verify", built, "--seed", "4", "--json").stdout)
    second = json.loads(run_cli("verify", built, "--seed", "4", "--json").stdout)
    assert first == second


def test_human_output_names_the_outcome_and_the_steps(built, run_cli):
    result = run_cli("verify", built, "--seed", "2")
    assert "outcome: S, successful" in result.stdout
    assert "PICK_RESULT = 1 (RES_OK), agrees with the cell" in result.stdout
    assert "B1 first edge" in result.stdout and "close the gripper" in result.stdout


def test_report_folder_gets_the_verdict_and_the_events(built, run_cli, tmp_path):
    result = run_cli("verify", built, "--report", tmp_path / "report")
    assert result.exit_code == 0, result.output  # seed 0 of the sample cell picks the cable
    verdict = json.loads((tmp_path / "report" / "verdict.json").read_text())
    assert verdict["outcome"] == "S" and verdict["program_result"] == 1
    assert (tmp_path / "report" / "events.csv").read_text().startswith("t_s,kind,detail\n")


def test_a_tree_without_a_manifest_is_bad_input(tmp_path, run_cli):
    result = run_cli("verify", tmp_path)
    assert result.exit_code == 2
    assert "no manifest" in result.stderr


def test_an_edited_program_is_verified_as_it_is_with_a_note(built, run_cli):
    program = built / "R1" / "Program" / "PICK_DLO.src"
    program.write_bytes(program.read_bytes() + b";edited on the controller\r\n")
    result = run_cli("verify", built, "--seed", "1")
    assert "was changed since krlgen wrote it; it is verified as it is" in result.stderr


def test_gui_without_a_display_is_refused(built, run_cli, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    result = run_cli("verify", built, "--gui")
    assert result.exit_code == 2 and "--gui needs a display" in result.stderr


def test_a_bad_signal_in_the_data_list_is_named_at_its_dat_line(built, run_cli):
    # Found by the property test: `SIGNAL B1_IN IN[17]` (the `$` lost) was reported against the
    # .src without a line, so the user could not find it.
    data_list = built / "R1" / "Program" / "PICK_DLO.dat"
    text = data_list.read_bytes().decode("ascii")
    assert text.count("SIGNAL B1_IN $IN[17]") == 1
    data_list.write_bytes(text.replace("SIGNAL B1_IN $IN[17]", "SIGNAL B1_IN IN[17]").encode())
    line = text[: text.index("SIGNAL B1_IN")].count("\n") + 1
    message = "error: SIGNAL B1_IN: IN is not modelled, only $IN and $OUT"
    for command in (["verify", built], ["run", built / "R1" / "Program" / "PICK_DLO.src"]):
        result = run_cli(*command)
        assert result.exit_code == 2, result.output
        assert result.stderr.splitlines()[0] == f"{data_list}:{line}:1: {message}"


def test_a_cell_file_given_where_the_tree_belongs_says_build_it_first(run_cli):
    # Before: "no manifest" at cell.yaml/.krlgen/manifest.json:1:1 (issue 14).
    cell = SAMPLES / "cell.yaml"
    result = run_cli("verify", cell)
    assert result.exit_code == 2
    assert f"{cell}:1:1: error: this is a cell file, not a built tree: build it first" in (
        result.stderr
    )


def test_a_manifest_whose_cell_file_is_no_path_is_bad_input(built, run_cli):
    # Before: a TypeError traceback (issue 14).
    manifest = built / ".krlgen" / "manifest.json"
    data = json.loads(manifest.read_text())
    manifest.write_text(json.dumps({**data, "cell_file": 42}))
    result = run_cli("verify", built, catch_exceptions=True)
    assert exit_code_of(result) == 2, result.output
    assert "cell_file is 42, not a path: the manifest is damaged; build again" in result.stderr


def test_verifying_against_another_cell_than_the_tree_was_built_from_says_so(built, run_cli):
    # Before: it ran without a word (issue 14); the manifest has the cell file's digest.
    other = SAMPLES / "cable_a_white.yaml"
    result = run_cli("verify", built, "--cell", other)
    assert f"note: {built} was built from " in result.stderr
    assert f"not from {other} as it is now" in result.stderr
    same = run_cli("verify", built, "--cell", SAMPLES / "cell.yaml")
    assert "was built from" not in same.stderr


def test_a_cell_file_changed_since_the_build_is_named(tmp_path, run_cli):
    cell = tmp_path / "cell.yaml"
    cell.write_text((SAMPLES / "cell.yaml").read_text())
    tree = tmp_path / "KRC"
    assert run_cli("build", cell, "-o", tree).exit_code == 0
    cell.write_text(cell.read_text() + "# edited after the build\n")
    result = run_cli("verify", tree)
    assert f"note: {cell} was changed since {tree} was built from it" in result.stderr


def test_verify_of_a_built_tree_does_not_load_the_templates_engine(built):
    # `verify` renders nothing when it runs the tree as it is: Jinja (about 25 ms of every
    # process, 0.25 % of a 100-trial sweep's 10 s) is imported only where a rendering begins.
    import subprocess
    import sys

    run = subprocess.run(
        [
            sys.executable,
            "-X",
            "importtime",
            "-m",
            "krlgen.cli",
            "verify",
            str(built),
            "--seed",
            "1",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    imported = [line.split("|")[-1].strip() for line in run.stderr.splitlines() if "|" in line]
    assert "krlgen.generate.render" in imported
    assert "jinja2" not in imported
