"""The `krlgen` command line.

Exit codes: 0 success; 1 the command ran but refused or found a failure (edited files not
overwritten); 2 bad input or usage. Bad input never shows a traceback.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from krlgen import __version__
from krlgen.cli.errors import EXIT_BAD_INPUT, EXIT_REFUSED, bad_input, fail, unreachable_start
from krlgen.cli.sweeps import coverage_lines, fault_names, verify_every_fault, verify_sweep
from krlgen.model.diagnostics import InputError
from verifier.controller.values import KrlRuntimeError

# The processes of a sweep or a tune: the same option for both commands.
jobs_option = click.option(
    "--jobs",
    type=click.IntRange(1, 256),
    default=None,
    metavar="J",
    help="Processes for the trials (default: all cores).",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="krlgen")
def main() -> None:
    """Generate KUKA KRL for picking up hanging cables, and verify it in simulation."""


@main.command()
@click.argument("cell_file", metavar="CELL.yaml")
@click.option(
    "-o",
    "--output",
    "out_dir",
    default="KRC",
    show_default=True,
    metavar="DIR",
    help="The controller tree to write (R1/Program/... inside it).",
)
@click.option(
    "--force",
    is_flag=True,
    help="Overwrite files changed since krlgen wrote them; the old ones are kept in "
    "DIR/.krlgen/backup/.",
)
@click.option(
    "--templates",
    "site_templates",
    metavar="DIR",
    help="A folder of templates that override the shipped ones with the same name.",
)
def build(cell_file: str, out_dir: str, force: bool, site_templates: str | None) -> None:
    """Validate CELL.yaml and write the KRL program of the pick skill into DIR."""
    from krlgen.generate.output import OverwriteRefused, write_tree
    from krlgen.generate.render import render_skill
    from krlgen.model.cell import load_cell

    templates = None
    if site_templates is not None:
        templates = Path(site_templates)
        if not templates.is_dir():
            fail(f"krlgen build: --templates {site_templates}: no such folder")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        fail(f"krlgen build: -o {out_dir}: is a file, not a folder")
    try:
        cell = load_cell(cell_file)
        files = render_skill(cell, cell_file, templates)
        report = write_tree(out, files, Path(cell_file), force=force)
    except InputError as exc:
        bad_input(exc, f"krlgen build: {cell_file}: nothing written")
    except OverwriteRefused as exc:
        for path in exc.paths:
            click.echo(f"{path}: changed since krlgen wrote it; not overwritten", err=True)
        fail(
            "krlgen build: nothing written; use --force to overwrite (the old files are kept "
            f"as backups in {out / '.krlgen' / 'backup'})",
            EXIT_REFUSED,
        )
    except OSError as exc:
        fail(f"krlgen build: cannot write {exc.filename or out_dir}: {exc.strerror}")

    for path in report.finished:
        click.echo(f"finished the build that was interrupted: moved {path} into place")
    for original, backup in report.backups:
        click.echo(f"kept {original} as {backup}")
    for path in report.written:
        click.echo(f"wrote {path}")
    for path in report.unchanged:
        click.echo(f"unchanged {path}")
    for path in report.no_longer_built:
        click.echo(f"left alone {path} (an earlier build wrote it; this cell does not)")
    click.echo(
        f"Copy {out / 'R1' / 'Program'} onto the controller's R1\\Program and call "
        f"{cell.skill.name}(V_S, V_F) with the gripper at the start pose."
    )


@main.command()
@click.argument("paths", nargs=-1, required=True, metavar="PATH...")
@click.option(
    "--profile",
    type=click.Choice(["krc1", "krc2", "krc4"]),
    default="krc1",
    show_default=True,
    help="The controller generation whose KRL is allowed.",
)
@click.option("--syntax-only", is_flag=True, help="Report syntax errors only.")
def check(paths: tuple[str, ...], profile: str, syntax_only: bool) -> None:
    """Parse and check KRL files, or every .src/.dat/.sub under a folder (a KRC/ tree, a backup)."""
    from krlgen.model.diagnostics import Finding
    from verifier.krl.checks import check_tree
    from verifier.krl.parser import decode_source
    from verifier.krl.program_tree import load_tree

    tree = load_tree([Path(p) for p in paths])
    for path, reason in tree.unreadable:
        click.echo(f"{path}: error: cannot be read: {reason}", err=True)
    findings = [Finding(e.file, e.line, e.column, e.message) for e in tree.syntax_errors]
    sources = {e.file: e.source_line for e in tree.syntax_errors}
    if not syntax_only:
        findings += check_tree(tree, profile)
    lines_cache: dict[str, list[str]] = {}
    for finding in sorted(findings, key=lambda f: (f.file, f.line, f.col)):
        if finding.file in sources and finding.line == next(
            e.line for e in tree.syntax_errors if e.file == finding.file
        ):
            source_line = sources[finding.file]
        else:
            if finding.file not in lines_cache:
                try:
                    lines_cache[finding.file] = decode_source(
                        Path(finding.file).read_bytes()
                    ).splitlines()
                except OSError:
                    lines_cache[finding.file] = []
            lines = lines_cache[finding.file]
            source_line = lines[finding.line - 1] if 0 < finding.line <= len(lines) else ""
        click.echo(finding.with_source(source_line))
    errors = sum(f.severity == "error" for f in findings)
    warnings = len(findings) - errors
    files = len(tree.files) + len(tree.syntax_errors)
    click.echo(
        f"krlgen check: {files} file{'s' * (files != 1)}, {errors} error"
        f"{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}",
        err=True,
    )
    if tree.unreadable or files == 0:
        if files == 0 and not tree.unreadable:
            click.echo("krlgen check: no .src, .dat or .sub file found", err=True)
        sys.exit(EXIT_BAD_INPUT)
    sys.exit(EXIT_REFUSED if errors else 0)


@main.command()
@click.argument("program", metavar="PROGRAM.src")
@click.option(
    "--cell",
    "cell_file",
    metavar="CELL.yaml",
    help="Start at the cell's start pose, its barriers seeing the ideal cable (else "
    "HOME, no tool, inputs FALSE).",
)
@click.option("--stimulus", metavar="FILE", help="YAML list of {at: s, input: N, value: bool}.")
@click.option(
    "--arg",
    "args",
    multiple=True,
    metavar="VALUE",
    help="A value for the program's next parameter (INT, REAL, TRUE/FALSE); repeatable.",
)
@click.option(
    "--until",
    "until_s",
    type=float,
    default=60.0,
    show_default=True,
    help="Stop with an error after this much simulated time (s).",
)
@click.option(
    "--profile", type=click.Choice(["krc1", "krc2", "krc4"]), default="krc1", show_default=True
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--trace", is_flag=True, help="Record every executed line (with --json).")
def run(
    program: str,
    cell_file: str | None,
    stimulus: str | None,
    args: tuple[str, ...],
    until_s: float,
    profile: str,
    as_json: bool,
    trace: bool,
) -> None:
    """Run a KRL program (the files of its folder are loaded with it) on the controller model."""
    import json

    from verifier.controller.kinematics import KinematicsError
    from verifier.controller.krc import HOME
    from verifier.trial.run import load_stimulus, parse_argument, report, run_program

    path = Path(program)
    if not path.is_file():
        fail(f"krlgen run: {program}: no such file")
    try:
        values = tuple(parse_argument(a) for a in args)
    except ValueError as exc:
        fail(f"krlgen run: --arg: {exc}")
    try:
        changes = load_stimulus(Path(stimulus)) if stimulus else []
        cell = None
        if cell_file is not None:
            from krlgen.model.cell import load_cell

            cell = load_cell(cell_file)
            if not values and path.stem.upper() == cell.skill.name.upper():
                values = (cell.skill.v_scan, cell.skill.v_feed)
        controller, result = run_program(path, values, changes, until_s, trace, HOME, profile, cell)
    except InputError as exc:
        bad_input(exc, f"krlgen run: {program}: not run")
    except KinematicsError as exc:
        unreachable_start(cell_file, exc, f"krlgen run: {program}: not run")
    except KrlRuntimeError as exc:  # the program cannot start: no such routine, a bad data list
        if exc.file:
            click.echo(f"{exc.where}: error: {exc.text}", err=True)
            fail(f"krlgen run: {program}: not run")
        fail(f"krlgen run: {program}: {exc}")
    if as_json:
        click.echo(json.dumps(report(controller, result, trace), indent=1))
    else:
        click.echo(f"ran {program} for {result.time_s:.3f} s of simulated time: {result.status}")
        kinds: dict[str, int] = {}
        for event in result.events:
            kinds[event["kind"]] = kinds.get(event["kind"], 0) + 1
        if kinds:
            click.echo("events: " + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())))
        changed = controller.changed_data()
        if changed:
            click.echo("data-list variables the run changed (not written back into the files):")
        values = controller.data_lists()
        for name in changed:
            click.echo(f"  {name} = {_krl_text(values.get(name.partition('.')[2]))}")
        if result.error is not None:
            number = f" (message {result.error.number})" if result.error.number else ""
            click.echo(
                f"{result.error.where}: error: {result.error.text}{number}",
                err=True,
            )
    sys.exit(0 if result.status == "ok" else EXIT_REFUSED)


@main.command()
@click.argument("krc", default="KRC", required=False, metavar="[KRC/]")
@click.option(
    "--cell",
    "cell_file",
    metavar="CELL.yaml",
    help="The cell to verify against (default: the one the manifest names).",
)
@click.option(
    "--seed",
    type=int,
    default=0,
    show_default=True,
    help="Draws the cable's place and shape and the barriers' jitter.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option(
    "--report",
    "report_dir",
    metavar="DIR",
    help="Write verdict.json, events.csv, timeline.png and views of the cell (view_*.png).",
)
@click.option(
    "--gui",
    is_flag=True,
    help="Show the cell in PyBullet's window (needs a display), in real time.",
)
@click.option(
    "--trials",
    type=click.IntRange(1, 100_000),
    default=None,
    metavar="N",
    help="Run N randomised trials per condition and count S, f and U.",
)
@click.option(
    "--vary",
    multiple=True,
    metavar="KEY=V1,V2,...",
    help="A cell-file key and its values, one condition each; several make a grid.",
)
@jobs_option
@click.option(
    "--trial",
    "only_trial",
    type=click.IntRange(0, None),
    default=None,
    metavar="K",
    help="Replay trial K of the sweep with this --seed and --vary, alone.",
)
@click.option(
    "--coverage",
    is_flag=True,
    help="Report which lines of the .src files ran, over all trials (annotated listings in "
    "--report DIR/coverage/).",
)
@click.option(
    "--fault",
    "fault_names",
    multiple=True,
    callback=lambda ctx, param, values: fault_names(values),
    metavar="NAME",
    help="Inject the fault NAME into the physical cell (b1_dead, valve_stuck, ...; repeatable; "
    "`none` for none). Default: the cell file's faults.active.",
)
@click.option(
    "--faults",
    "every_fault",
    type=click.Choice(["all"]),
    default=None,
    help="Run each fault alone, once with --seed, and judge whether the program handled it.",
)
def verify(
    krc: str,
    cell_file: str | None,
    seed: int,
    as_json: bool,
    report_dir: str | None,
    gui: bool,
    trials: int | None,
    vary: tuple[str, ...],
    jobs: int | None,
    only_trial: int | None,
    coverage: bool,
    fault_names: tuple[str, ...] | None,
    every_fault: str | None,
) -> None:
    """Run what `krlgen build` wrote against the simulated cell and judge the pick (one trial, or
    a Monte Carlo sweep with --trials, or every fault once with --faults all)."""
    import json

    from krlgen.generate.output import read_manifest
    from verifier.controller.kinematics import KinematicsError
    from verifier.trial.verify import human, locate, trial, write_report

    if every_fault:
        if fault_names is not None or trials is not None or vary or only_trial is not None or gui:
            fail(
                "krlgen verify: --faults all runs each fault alone, once: not with --fault, "
                "--trials, --vary, --trial or --gui"
            )
        verify_every_fault(krc, cell_file, seed, as_json, report_dir, coverage)
    if trials is not None or vary or only_trial is not None:
        verify_sweep(
            krc,
            cell_file,
            seed,
            as_json,
            report_dir,
            trials or 1,
            vary,
            jobs,
            only_trial,
            coverage=coverage,
            faults=fault_names,
        )
    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        from verifier.experiments.fault_runs import judge
        from verifier.trial.faults import faults_for

        injected = faults_for(cell, fault_names)
        recorder = None
        if report_dir:
            from verifier.trial.report import TrialRecorder

            recorder = TrialRecorder(cell)
        if gui and not os.environ.get("DISPLAY"):
            fail("krlgen verify: --gui needs a display ($DISPLAY is not set)")
        verdict = trial(
            cell, folder, seed, gui=gui, recorder=recorder, coverage=coverage, faults=injected
        )
    except InputError as exc:
        bad_input(exc, "krlgen verify: nothing verified")
    except KrlRuntimeError as exc:  # the program cannot start: no such routine, a bad data list
        where = exc.where if exc.file else folder / f"{cell.skill.name}.src"
        click.echo(f"{where}: error: {exc.text}", err=True)
        fail("krlgen verify: nothing verified")
    except KinematicsError as exc:
        named = cell_file or read_manifest(Path(krc))["cell_file"]
        unreachable_start(named, exc, "krlgen verify: nothing verified")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    if report_dir:
        write_report(Path(report_dir), verdict, recorder)
    lines = coverage_lines(folder, [verdict], report_dir, as_json) if coverage else None
    # With faults injected, passing means handling them as skill.md demands, not picking.
    passed = verdict.outcome == "S" and verdict.agrees
    if injected:
        passed, why = judge(injected, verdict, cell)
    if as_json:
        out = verdict.as_json()
        if injected:
            out["faults"] = {"names": [f.name for f in injected], "handled": passed, "why": why}
        if lines is not None:
            out["coverage"] = lines
        click.echo(json.dumps(out, indent=1))
    else:
        click.echo(human(verdict))
        if injected:
            click.echo("faults: " + "; ".join(f"{f.name} ({f.what})" for f in injected))
            click.echo(f"handled: {'yes' if passed else 'NO'}, {why}")
        for line in lines or []:
            click.echo(line)
        if verdict.error is not None:  # where the program stopped, as `krlgen run` says it
            error = verdict.error
            where = f"{error['file']}:{error['line']}: " if error["file"] else ""
            click.echo(f"{where}error: {error['message']}", err=True)
    sys.exit(0 if passed else EXIT_REFUSED)


@main.command()
@click.argument("cell_file", metavar="CELL.yaml")
@click.option(
    "--target",
    type=click.FloatRange(0.0, 1.0, max_open=True),
    default=0.99,
    show_default=True,
    help="The lower 95 % bound of the S rate to reach.",
)
@click.option(
    "--trials",
    type=click.IntRange(1, 100_000),
    default=None,
    metavar="N",
    help="Trials per velocity (default: the fewest that can reach the target).",
)
@jobs_option
@click.option("--seed", type=int, default=0, show_default=True)
@click.option(
    "--highest",
    type=float,
    default=None,
    metavar="M/S",
    help="The fastest v_S to try (default: the robot's path limit).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def tune(
    cell_file: str,
    target: float,
    trials: int | None,
    jobs: int | None,
    seed: int,
    highest: float | None,
    as_json: bool,
) -> None:
    """Find the highest v_S whose S rate's lower 95 % bound reaches the target (physical cell)."""
    import json
    from dataclasses import asdict

    from krlgen.model.cell import load_cell
    from verifier.experiments.tune import trials_needed
    from verifier.experiments.tune import tune as find

    if trials is not None and trials < trials_needed(target):
        fail(
            f"krlgen tune: {trials} trials cannot show a lower 95 % bound of {target:g} even if "
            f"all succeed; use at least {trials_needed(target)}"
        )
    try:
        cell = load_cell(cell_file)
        best, own, steps = find(cell, target, trials, seed, jobs or os.cpu_count() or 1, highest)
    except InputError as exc:
        bad_input(exc, f"krlgen tune: {cell_file}: not tuned")
    gained = None
    if best is not None and own.cycle_time_s and best.cycle_time_s:
        gained = own.cycle_time_s - best.cycle_time_s
    if as_json:
        click.echo(
            json.dumps(
                {
                    "target": target,
                    "trials": trials or trials_needed(target),
                    "best": asdict(best) if best else None,
                    "cell": asdict(own),
                    "cycle_time_gained_s": gained,
                    "steps": [asdict(s) for s in steps],
                },
                indent=1,
            )
        )
    else:
        for step in steps:
            click.echo(
                f"v_S {step.v_scan:.3f} m/s: S {step.successes}/{step.trials}, lower 95 % "
                f"bound {step.lower:.3f} -> {'passes' if step.passed else 'fails'}"
            )
        if best is None:
            click.echo(f"even the cell's v_S {own.v_scan:g} m/s does not reach {target:g}")
        else:
            click.echo(f"highest v_S: {best.v_scan:.3f} m/s (the cell has {own.v_scan:g} m/s)")
            if gained is not None:
                click.echo(
                    f"cycle time {best.cycle_time_s:.3f} s against {own.cycle_time_s:.3f} s: "
                    f"{gained:+.3f} s gained"
                )
    sys.exit(0 if best is not None else EXIT_REFUSED)


def _krl_text(value) -> str:
    """A run's value as a KRL programmer reads it: aggregates with 3 decimals."""
    if isinstance(value, dict):
        return "{" + ",".join(f"{k} {_krl_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, float):
        return f"{value:.3f}"
    if isinstance(value, list):
        return "[" + ",".join(_krl_text(v) for v in value) + "]"
    if isinstance(value, str) and not value.startswith("#"):
        return f'"{value}"'
    return "(unset)" if value is None else str(value)


if __name__ == "__main__":
    main()
