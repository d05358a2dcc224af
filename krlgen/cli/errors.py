"""How the `krlgen` command line reports bad input: every finding as `file:line:col: error:`,
then a one-line summary, and exit 2; never a traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from krlgen.model.diagnostics import InputError

EXIT_REFUSED = 1
EXIT_BAD_INPUT = 2


def bad_input(exc: InputError, summary: str) -> None:
    """Print every finding of bad input, then the summary, and exit 2."""
    for finding in exc.findings:
        click.echo(str(finding), err=True)
    fail(summary)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    """Print `message` on stderr and exit with `code` (2: bad input)."""
    click.echo(message, err=True)
    sys.exit(code)


def unreachable_start(cell_file: str, exc: Exception, summary: str) -> None:
    """Bad input: the robot cannot stand at the cell's start pose; the finding points at it."""
    from krlgen.model.diagnostics import Finding
    from krlgen.model.yaml_source import line_of, load_yaml

    try:
        _, lines = load_yaml(Path(cell_file).read_text(encoding="utf-8-sig"), cell_file)
    except (OSError, ValueError, InputError):
        lines = {}
    message = f"the robot cannot stand there with this robot.base and robot.tool: {exc}"
    where = line_of(lines, ("skill", "start"))
    bad_input(InputError([Finding(cell_file, *where, message, "skill.start")]), summary)
