"""Property tests: whatever a cell file holds, `krlgen build` ends in files or a clear error."""

from __future__ import annotations

import shutil

from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from fuzzing import examples
from krlgen.model.cell import load_cell
from support import SAMPLES
from support.cli import exit_code_of

SAMPLE = (SAMPLES / "cell.yaml").read_text(encoding="utf-8")
TOKENS = [
    ":",
    "-",
    " ",
    "\n",
    "{",
    "}",
    "[",
    "]",
    "'",
    '"',
    "#",
    "0",
    "-1",
    "1e9",
    "mm",
    "kg",
    "&a",
    "*a",
    "!!python/object",
    "null",
    "true",
    "\t",
    "\u00e4",
    "name: X",
    "  extra: 1",
]


@st.composite
def mutated_cell(draw) -> str:
    text = SAMPLE
    for _ in range(draw(st.integers(1, 5))):
        at = draw(st.integers(0, len(text)))
        kind = draw(st.sampled_from(["delete", "token", "text"]))
        if kind == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 30)) :]
        elif kind == "token":
            text = text[:at] + draw(st.sampled_from(TOKENS)) + text[at:]
        else:
            text = text[:at] + draw(st.text(max_size=6)) + text[at:]
    return text


@settings(
    max_examples=examples(120),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(mutated_cell())
# Found by make fuzz: a mutation that renames the skill still builds, into files of that name.
@example(SAMPLE.replace("  name: PICK_DLO", "  name: nullPICK_DLO"))
def test_mutated_cell_builds_or_fails_cleanly(tmp_path, run_cli, text):
    cell = tmp_path / "cell.yaml"
    cell.write_text(text, encoding="utf-8", errors="surrogatepass")
    out = tmp_path / "KRC"
    shutil.rmtree(out, ignore_errors=True)  # tmp_path is the same for every example
    result = run_cli("build", cell, "-o", out, "--force", catch_exceptions=True)
    code = exit_code_of(result)  # an exception fails here, with its traceback
    event(f"exit {code}")
    lines = result.stderr.splitlines()
    if code == 0:  # the files are written (named after the skill) and the stderr is empty
        assert lines == [], result.stderr
        name = load_cell(cell).skill.name  # a mutation may have renamed the skill
        assert f"wrote {out / 'R1' / 'Program' / f'{name}.src'}" in result.stdout
        assert (out / "R1" / "Program" / f"{name}.dat").is_file()
    else:  # bad input: findings naming the cell file, then the summary; nothing written
        assert code == 2, (code, result.output)
        assert lines[-1] == f"krlgen build: {cell}: nothing written", result.stderr
        assert any(line.startswith(f"{cell}:") and ": error: " in line for line in lines[:-1])
        assert not (out / "R1").exists()
