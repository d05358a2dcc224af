"""Property tests: whatever the bytes, parsing ends in a tree or the project's own syntax error,
and the static checks of any tree that parsed end in findings, never in another exception."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SAMPLES
from fuzzing import examples
from krlgen.generate.render import render_skill
from krlgen.model.cell import load_cell
from verifier.krl.checks import check_tree
from verifier.krl.parser import KrlSyntaxError, decode_source, parse_text
from verifier.krl.program_tree import KrlModule, ProgramTree

FILES = render_skill(load_cell(SAMPLES / "cell.yaml"), "cell.yaml")
SRC = FILES["R1/Program/PICK_DLO.src"]
DAT = FILES["R1/Program/PICK_DLO.dat"]
TOKENS = [
    "IF",
    "THEN",
    "ENDIF",
    "END",
    "DEF",
    "(",
    ")",
    "=",
    "==",
    ",",
    ";",
    ":",
    "[",
    "]",
    "{",
    "}",
    '"',
    "'",
    "#",
    "$",
    "&",
    "\r\n",
    "\n",
    "\t",
    " ",
    "LIN",
    "INTERRUPT",
    "DECL",
    "1.5",
    "'H1F'",
    "\xe4",
    "\x00",
    "\xff",
    "RESUME",
    "WAIT FOR",
    "ENDLOOP",
    "GLOBAL",
    ".",
    "%{PE}",
]


@st.composite
def mutated(draw, original: bytes) -> bytes:
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(data)))
        kind = draw(st.sampled_from(["delete", "insert", "token", "duplicate_line"]))
        if kind == "delete":
            data[at : at + draw(st.integers(1, 40))] = b""
        elif kind == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "token":
            data[at:at] = draw(st.sampled_from(TOKENS)).encode("latin-1")
        else:
            start = data.rfind(b"\n", 0, at) + 1
            end = data.find(b"\n", at)
            data[at:at] = data[start : end if end >= 0 else len(data)]
    return bytes(data)


def parse_and_check(data: bytes, name: str) -> None:
    try:
        module = parse_text(decode_source(data), name)
    except KrlSyntaxError as exc:
        assert exc.line >= 1 and exc.column >= 1 and exc.message
        return
    entry = KrlModule(name="PICK_DLO", folder=SAMPLES)
    if module.datalist is not None:
        entry.data = module
    else:
        entry.code = module
    findings = check_tree(ProgramTree(modules=[entry], by_name={"PICK_DLO": entry}), "krc1")
    assert all(f.line >= 1 for f in findings)


@settings(max_examples=examples(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(SRC))
def test_mutated_source_parses_or_raises_a_krl_syntax_error(data):
    parse_and_check(data, "PICK_DLO.src")


@settings(max_examples=examples(100), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(DAT))
def test_mutated_data_list_parses_or_raises_a_krl_syntax_error(data):
    parse_and_check(data, "PICK_DLO.dat")


@settings(max_examples=examples(100), deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_parse_or_raise_a_krl_syntax_error(data):
    parse_and_check(data, "RANDOM.src")


@settings(
    max_examples=examples(60),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(mutated(SRC))
def test_check_and_run_of_a_mutated_program_end_cleanly(tmp_path, run_cli, data):
    program = tmp_path / "PICK_DLO.src"
    program.write_bytes(data)
    (tmp_path / "PICK_DLO.dat").write_bytes(DAT)
    checked = run_cli("check", tmp_path)
    assert checked.exit_code in (0, 1), checked.stdout
    ran = run_cli("run", program, "--arg", "0.2", "--arg", "0.1", "--until", "3")
    assert ran.exit_code in (0, 1, 2), ran.stderr
    assert "Traceback" not in ran.stderr
