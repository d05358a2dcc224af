"""The options more than one command has, defined once: the same name, type and range
everywhere; the help says what the option means for that command."""

from __future__ import annotations

import math

import click

from krlgen.model.controllers import OPERATING_MODES, PROFILES

as_json = click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")

# The processes of a sweep or a tune.
jobs = click.option(
    "--jobs",
    type=click.IntRange(1, 256),
    default=None,
    metavar="J",
    help="Processes for the trials (default: all cores).",
)

# Or the workers of a dask.distributed cluster (docs/cluster.md).
scheduler = click.option(
    "--scheduler",
    envvar="KRLGEN_SCHEDULER",
    default=None,
    metavar="ADDRESS",
    help="Run the trials on the dask.distributed cluster of this scheduler (tcp://host:8786) "
    "instead of local processes (default: $KRLGEN_SCHEDULER, unless --jobs is given).",
)

profile = click.option(
    "--profile",
    type=click.Choice(list(PROFILES)),
    default="krc1",
    show_default=True,
    help="The controller generation whose KRL is allowed.",
)


def cell(help: str):
    """--cell CELL.yaml: a cell file (one that cannot be read is a finding of its loader, with
    file:line:col like every other finding of a cell file)."""
    return click.option("--cell", "cell_file", type=click.Path(), metavar="CELL.yaml", help=help)


def seed(help: str):
    """--seed S: the seed every random draw derives from (0 and up)."""
    return click.option(
        "--seed", type=click.IntRange(0, None), default=0, show_default=True, help=help
    )


def trials(help: str):
    """--trials N: randomised trials (per condition, per velocity)."""
    return click.option(
        "--trials", type=click.IntRange(1, 100_000), default=None, metavar="N", help=help
    )


model_uncertainty = click.option(
    "--model-uncertainty",
    is_flag=True,
    help="Draw the model's uncertain parameters (the cell file's simulation.uncertainty) per "
    "trial, and say which of them moves the S rate most.",
)


# How the operator runs the program (the controller's modes, override and stops).
mode = click.option(
    "--mode",
    type=click.Choice(list(OPERATING_MODES)),
    default=None,
    help="Operating mode ($MODE_OP): T1 limits the TCP and the flange to 250 mm/s. "
    "Default: AUT (verify: the cell file's operation.mode).",
)
override = click.option(
    "--override",
    type=click.IntRange(0, 100),
    default=None,
    metavar="PERCENT",
    help="Program override $OV_PRO, 0..100 % (default 100; verify: operation.override).",
)


# The longest run `--until` allows: an hour of simulated time (a pick takes seconds; an hour of a
# loop that never waits costs minutes of the machine's time).
UNTIL_MAX_S = 3600.0


def _until(ctx, param, value):
    if not math.isfinite(value) or not 0 < value <= UNTIL_MAX_S:
        raise click.BadParameter(
            f"{value:g}: a time above 0 s and at most {UNTIL_MAX_S:g} s of simulated time"
        )
    return value


until = click.option(
    "--until",
    "until_s",
    type=float,
    default=60.0,
    show_default=True,
    callback=_until,
    metavar="SECONDS",
    help="Stop with an error after this much simulated time (s, at most an hour).",
)


def _stops(ctx, param, values):
    stops = []
    for text in values:
        at, _, duration = text.partition(":")
        try:
            stop = (float(at), float(duration) if duration else 1.0)
        except ValueError:
            raise click.BadParameter(f"{text!r}: SECONDS or SECONDS:DURATION") from None
        if not all(map(math.isfinite, stop)) or stop[0] < 0 or stop[1] <= 0:
            raise click.BadParameter(f"{text!r}: a time of 0 s or more, a duration above 0 s")
        stops.append(stop)
    return tuple(stops)


stop = click.option(
    "--stop",
    "stops",
    multiple=True,
    callback=_stops,
    metavar="AT[:FOR]",
    help="The operator stops the program AT seconds after its start and starts it again FOR "
    "seconds later (default 1 s); repeatable. The robot brakes on its path and goes on from there.",
)


def report_folder(ctx, param, value):
    """--report DIR, checked before anything runs (issue 14: a sweep ran every trial, then
    failed on a file given as DIR): an existing folder or one that can be made, writable."""
    if value is None:
        return None
    import tempfile
    from pathlib import Path

    path = Path(value)
    if path.exists() and not path.is_dir():
        raise click.BadParameter(f"{value}: is a file, not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise click.BadParameter(f"{value}: {existing} is a file, not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise click.BadParameter(f"{value}: cannot be written ({exc.strerror or exc})") from None
    return value


def report(help: str):
    """--report DIR: where the command writes its report, checked before anything runs."""
    return click.option("--report", "report_dir", metavar="DIR", callback=report_folder, help=help)
