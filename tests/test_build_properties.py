"""Property tests: whatever a cell file holds, `krlgen build` ends in files or a clear error."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SAMPLES
from fuzzing import examples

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
def test_mutated_cell_builds_or_fails_cleanly(tmp_path, run_cli, text):
    cell = tmp_path / "cell.yaml"
    cell.write_text(text, encoding="utf-8", errors="surrogatepass")
    out = tmp_path / "KRC"
    result = run_cli("build", cell, "-o", out, "--force")
    assert result.exit_code in (0, 2), result.stderr
    if result.exit_code == 2:
        assert f"{cell}:" in result.stderr and ": error: " in result.stderr
        assert "Traceback" not in result.stderr
