"""One table of controller facts (krlgen.model.controllers): `krlgen check`, `krlgen run` and the
cell file all take their limits from it, so an index outside a system array's range is a finding
and a runtime error on the profile where it is outside, and nowhere else."""

from __future__ import annotations

from pathlib import Path

import pytest

SAMPLE_CELL = Path(__file__).resolve().parents[2] / "samples" / "cell.yaml"


def write_program(tmp_path, *lines: str, dat: str | None = None):
    """PROG.src with `lines` as its body (CR LF, as a controller writes it); PROG.dat if given."""
    src = tmp_path / "PROG.src"
    src.write_text(
        "DEF PROG()\r\n" + "".join(f"{line}\r\n" for line in lines) + "END\r\n", newline=""
    )
    if dat is not None:
        (tmp_path / "PROG.dat").write_text(dat, newline="")
    return src


# ---------------------------------------------------------------- krlgen check


def test_out_1025_is_a_check_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $OUT[1025]=TRUE")
    result = run_cli("check", prog)
    assert result.exit_code == 1
    assert (
        f"{prog}:2:8: error: $OUT[1025] does not exist on profile krc1 ($OUT[1..1024])"
        in result.stdout
    )


def test_out_1025_is_no_finding_on_krc2(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $OUT[1025]=TRUE")
    result = run_cli("check", "--profile", "krc2", prog)
    assert result.exit_code == 0, result.stdout


def test_flag_1000_is_a_check_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $FLAG[1000]=TRUE")
    result = run_cli("check", prog)
    assert result.exit_code == 1
    assert (
        f"{prog}:2:9: error: $FLAG[1000] does not exist on profile krc1 ($FLAG[1..999])"
        in result.stdout
    )


def test_flag_1000_is_no_finding_on_krc4(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $FLAG[1000]=TRUE")
    result = run_cli("check", "--profile", "krc4", prog)
    assert result.exit_code == 0, result.stdout


def test_timer_0_is_a_check_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $TIMER[0]=0")
    result = run_cli("check", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:10: error: $TIMER[0] does not exist on profile krc1 ($TIMER[1..16])" in (
        result.stdout
    )


def test_timer_flag_17_read_in_a_condition_is_a_check_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  WAIT FOR $TIMER_FLAG[17]")
    result = run_cli("check", prog)
    assert result.exit_code == 1
    assert (
        f"{prog}:2:24: error: $TIMER_FLAG[17] does not exist on profile krc1 ($TIMER_FLAG[1..16])"
        in result.stdout
    )


def test_in_1027_is_a_check_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  WAIT FOR $IN[1027]")
    result = run_cli("check", prog)
    assert result.exit_code == 1
    assert (
        f"{prog}:2:16: error: $IN[1027] does not exist on profile krc1 ($IN[1..1026])"
        in result.stdout
    )


def test_controller_inputs_1025_and_1026_are_no_finding_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  WAIT FOR $IN[1025] AND $IN[1026]")
    result = run_cli("check", prog)
    assert result.exit_code == 0, result.stdout


def test_signal_beyond_the_outputs_is_a_check_error_on_krc1(tmp_path, run_cli):
    dat = "DEFDAT PROG\r\n  SIGNAL VALVE $OUT[1025]\r\nENDDAT\r\n"
    write_program(tmp_path, "  VALVE=TRUE", dat=dat)
    result = run_cli("check", tmp_path)
    assert result.exit_code == 1
    assert (
        f"{tmp_path / 'PROG.dat'}:2:21: error: $OUT[1025] does not exist on profile krc1"
        in result.stdout
    )


# ---------------------------------------------------------------- krlgen run


def test_out_1025_is_a_runtime_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $OUT[1025]=TRUE")
    result = run_cli("run", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:3: error: Array index inadmissible: $OUT[1025] (1..1024)" in result.stderr


def test_out_1025_runs_on_krc2(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $OUT[1025]=TRUE")
    result = run_cli("run", "--profile", "krc2", prog)
    assert result.exit_code == 0, result.stderr


def test_flag_1000_is_a_runtime_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $FLAG[1000]=TRUE")
    result = run_cli("run", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:3: error: Array index inadmissible: $FLAG[1000] (1..999)" in result.stderr


def test_flag_1000_runs_on_krc4(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $FLAG[1000]=TRUE")
    result = run_cli("run", "--profile", "krc4", prog)
    assert result.exit_code == 0, result.stderr


def test_timer_0_is_a_runtime_error_on_krc1(tmp_path, run_cli):
    prog = write_program(tmp_path, "  $TIMER[0]=0")
    result = run_cli("run", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:3: error: Array index inadmissible: $TIMER[0] (1..16)" in result.stderr


def test_signal_beyond_the_outputs_is_a_runtime_error_on_krc1(tmp_path, run_cli):
    dat = "DEFDAT PROG\r\n  SIGNAL VALVE $OUT[1025]\r\nENDDAT\r\n"
    prog = write_program(tmp_path, "  VALVE=TRUE", dat=dat)
    result = run_cli("run", prog)
    assert result.exit_code == 1
    assert f"{prog}:2:3: error: Array index inadmissible: $OUT[1025] (1..1024)" in result.stderr


# ---------------------------------------------------------------- the cell file


def build(tmp_path, run_cli, old: str, new: str):
    text = SAMPLE_CELL.read_text(encoding="utf-8")
    assert old in text, f"the sample cell no longer contains {old!r}"
    text = text.replace(old, new, 1)
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    return run_cli("build", cell_file, "-o", tmp_path / "KRC")


@pytest.mark.parametrize("number", [1024, 1025, 1026])
def test_cell_wires_an_output_exactly_when_the_controller_has_it(number, tmp_path, run_cli):
    prog = write_program(tmp_path, f"  $OUT[{number}]=TRUE")
    controller_has_it = run_cli("run", prog).exit_code == 0
    built = build(tmp_path, run_cli, "gripper_open_out: 9", f"gripper_open_out: {number}")
    assert (built.exit_code == 0) == controller_has_it, built.stderr


@pytest.mark.parametrize("number", [1024, 1025, 1026])
def test_cell_wires_an_input_exactly_when_the_controller_lets_a_device_drive_it(
    number, tmp_path, run_cli
):
    prog = write_program(tmp_path, f"  WAIT FOR $IN[{number}]")
    stimulus = tmp_path / "stim.yaml"
    stimulus.write_text(f"- {{at: 0.0, input: {number}, value: true}}\n", encoding="utf-8")
    controller_has_it = run_cli("run", prog, "--stimulus", stimulus).exit_code == 0
    built = build(tmp_path, run_cli, "b1_in: 17", f"b1_in: {number}")
    assert (built.exit_code == 0) == controller_has_it, built.stderr


def test_b1_on_the_controllers_own_input_is_refused_with_why(tmp_path, run_cli):
    result = build(tmp_path, run_cli, "b1_in: 17", "b1_in: 1025")
    assert result.exit_code == 2
    assert (
        "io.b1_in: $IN[1025] is the controller's own input on profile krc1, "
        "not one a device can be wired to (1..1024)"
    ) in result.stderr
