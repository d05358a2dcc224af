"""Golden diagnostics: `krlgen check` on broken programs prints exactly the reviewed findings."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from support.cli import exit_code_of

BROKEN = Path(__file__).parent / "broken"
CASES = sorted(p for p in BROKEN.iterdir() if p.is_dir())
UPDATE = os.environ.get("KRLGEN_UPDATE_GOLDEN") == "1"


def test_there_are_at_least_thirty_broken_programs():
    assert len(CASES) >= 30


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_check_reports_the_golden_diagnostics(case, run_cli, monkeypatch):
    monkeypatch.chdir(case)
    result = run_cli("check", ".", catch_exceptions=True)
    code = exit_code_of(result)  # an exception fails here, with its traceback
    expected = case / "expected.txt"
    if UPDATE:
        expected.write_text(result.stdout, encoding="utf-8")
    assert result.stdout == expected.read_text(encoding="utf-8")
    has_error = ": error: " in result.stdout
    assert code == (1 if has_error else 0), result.stderr
