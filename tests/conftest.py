"""Shared fixtures: the sample cell's text and the command line. The helpers that are not
fixtures (paths, text edits, exit codes) are in tests/support/."""

from __future__ import annotations

import pytest

import fuzzing  # noqa: F401  (loads the Hypothesis profile before any test module)
from support import SAMPLES
from support.cli import invoke


@pytest.fixture
def sample_text() -> str:
    return (SAMPLES / "cell.yaml").read_text(encoding="utf-8")


@pytest.fixture
def run_cli():
    """Run `krlgen ARGS...` in-process; returns click's Result (exit_code, stdout, stderr).

    An exception propagates out of the test unless the call passes `catch_exceptions=True`; then
    `support.cli.exit_code_of(result)` tells an exit from a crash.
    """
    return invoke
