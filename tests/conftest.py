"""Shared fixtures: the sample cells, mutated copies of them, and the command line."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

import fuzzing  # noqa: F401  (loads the Hypothesis profile before any test module is imported)
from krlgen.cli import main

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "samples"
SAMPLE_CELLS = sorted(SAMPLES.glob("*.yaml"))


@pytest.fixture
def sample_text() -> str:
    return (SAMPLES / "cell.yaml").read_text(encoding="utf-8")


def mutate(text: str, old: str, new: str) -> str:
    """`text` with `old` replaced by `new`; `old` must be in it, so a test cannot go stale."""
    assert old in text, f"the sample no longer contains {old!r}"
    return text.replace(old, new, 1)


def line_of(text: str, fragment: str) -> int:
    """The 1-based line on which `fragment` first stands in `text`."""
    assert fragment in text, fragment
    return text[: text.index(fragment)].count("\n") + 1


@pytest.fixture
def run_cli():
    """Run `krlgen ARGS...` in-process; returns click's Result (exit_code, stdout, stderr)."""
    runner = CliRunner()

    def run(*args: str):
        return runner.invoke(main, [str(a) for a in args], catch_exceptions=False)

    return run
