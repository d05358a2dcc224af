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
from krlgen.diagnostics import InputError
from verifier.values import KrlRuntimeError

EXIT_REFUSED = 1
EXIT_BAD_INPUT = 2


def _bad_input(exc: InputError, summary: str) -> None:
    """Print every finding of bad input, then the summary, and exit 2."""
    for finding in exc.findings:
        click.echo(str(finding), err=True)
    _fail(summary)


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(message, err=True)
    sys.exit(code)


def _unreachable_start(cell_file: str, exc: Exception, summary: str) -> None:
    """Bad input: the robot cannot stand at the cell's start pose; the finding points at it."""
    from krlgen.diagnostics import Finding
    from krlgen.yaml_source import line_of, load_yaml

    try:
        _, lines = load_yaml(Path(cell_file).read_text(encoding="utf-8-sig"), cell_file)
    except (OSError, ValueError, InputError):
        lines = {}
    message = f"the robot cannot stand there with this robot.base and robot.tool: {exc}"
    where = line_of(lines, ("skill", "start"))
    _bad_input(InputError([Finding(cell_file, *where, message, "skill.start")]), summary)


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
    from krlgen.cell import load_cell
    from krlgen.output import OverwriteRefused, write_tree
    from krlgen.render import render_skill

    templates = None
    if site_templates is not None:
        templates = Path(site_templates)
        if not templates.is_dir():
            _fail(f"krlgen build: --templates {site_templates}: no such folder")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        _fail(f"krlgen build: -o {out_dir}: is a file, not a folder")
    try:
        cell = load_cell(cell_file)
        files = render_skill(cell, cell_file, templates)
        report = write_tree(out, files, Path(cell_file), force=force)
    except InputError as exc:
        _bad_input(exc, f"krlgen build: {cell_file}: nothing written")
    except OverwriteRefused as exc:
        for path in exc.paths:
            click.echo(f"{path}: changed since krlgen wrote it; not overwritten", err=True)
        _fail(
            "krlgen build: nothing written; use --force to overwrite (the old files are kept "
            f"as backups in {out / '.krlgen' / 'backup'})",
            EXIT_REFUSED,
        )
    except OSError as exc:
        _fail(f"krlgen build: cannot write {exc.filename or out_dir}: {exc.strerror}")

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
    from krlgen.diagnostics import Finding
    from verifier.checks import check_tree
    from verifier.parser import decode_source
    from verifier.program_tree import load_tree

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

    from verifier.controller import HOME
    from verifier.kinematics import KinematicsError
    from verifier.run import load_stimulus, parse_argument, report, run_program

    path = Path(program)
    if not path.is_file():
        _fail(f"krlgen run: {program}: no such file")
    try:
        values = tuple(parse_argument(a) for a in args)
    except ValueError as exc:
        _fail(f"krlgen run: --arg: {exc}")
    try:
        changes = load_stimulus(Path(stimulus)) if stimulus else []
        cell = None
        if cell_file is not None:
            from krlgen.cell import load_cell

            cell = load_cell(cell_file)
            if not values and path.stem.upper() == cell.skill.name.upper():
                values = (cell.skill.v_scan, cell.skill.v_feed)
        controller, result = run_program(path, values, changes, until_s, trace, HOME, profile, cell)
    except InputError as exc:
        _bad_input(exc, f"krlgen run: {program}: not run")
    except KinematicsError as exc:
        _unreachable_start(cell_file, exc, f"krlgen run: {program}: not run")
    except KrlRuntimeError as exc:
        _fail(f"krlgen run: {program}: {exc}")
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
                f"{result.error.file}:{result.error.line}: error: {result.error.text}{number}",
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
    callback=lambda ctx, param, values: _fault_names(values),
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

    from krlgen.output import read_manifest
    from verifier.kinematics import KinematicsError
    from verifier.verify import human, locate, trial, write_report

    if every_fault:
        if fault_names is not None or trials is not None or vary or only_trial is not None or gui:
            _fail(
                "krlgen verify: --faults all runs each fault alone, once: not with --fault, "
                "--trials, --vary, --trial or --gui"
            )
        _verify_every_fault(krc, cell_file, seed, as_json, report_dir, coverage)
    if trials is not None or vary or only_trial is not None:
        _verify_sweep(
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
        from verifier.fault_runs import judge
        from verifier.faults import faults_for

        injected = faults_for(cell, fault_names)
        recorder = None
        if report_dir:
            from verifier.report import TrialRecorder

            recorder = TrialRecorder(cell)
        if gui and not os.environ.get("DISPLAY"):
            _fail("krlgen verify: --gui needs a display ($DISPLAY is not set)")
        verdict = trial(
            cell, folder, seed, gui=gui, recorder=recorder, coverage=coverage, faults=injected
        )
    except InputError as exc:
        _bad_input(exc, "krlgen verify: nothing verified")
    except KrlRuntimeError as exc:  # the program cannot start: no such routine, a bad data list
        where = f"{exc.file}:{exc.line}" if exc.file else folder / f"{cell.skill.name}.src"
        click.echo(f"{where}: error: {exc.text}", err=True)
        _fail("krlgen verify: nothing verified")
    except KinematicsError as exc:
        named = cell_file or read_manifest(Path(krc))["cell_file"]
        _unreachable_start(named, exc, "krlgen verify: nothing verified")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    if report_dir:
        write_report(Path(report_dir), verdict, recorder)
    lines = _coverage(folder, [verdict], report_dir, as_json) if coverage else None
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


def _fault_names(values: tuple[str, ...]) -> tuple[str, ...] | None:
    """The --fault values as fault names (kebab or snake case; `none` for none); None when the
    option is not given (the cell file's faults.active then)."""
    if not values:
        return None
    from krlgen.cell import FAULT_NAMES

    names = []
    for value in values:
        name = value.strip().lower().replace("-", "_")
        if name == "none":
            continue
        if name not in FAULT_NAMES:
            raise click.BadParameter(
                f"{value!r} is no fault; the faults are {', '.join(FAULT_NAMES)}"
            )
        if name not in names:
            names.append(name)
    return tuple(names)


def _verify_every_fault(krc, cell_file, seed, as_json, report_dir, coverage):
    """--faults all: each fault alone, once with `seed`, judged; exit 1 when one was not
    handled (a silent failure, a runtime error of the program, a result skill.md does not
    allow, a crashed trial)."""
    import json

    from verifier.fault_runs import fault_table, run_every_fault
    from verifier.verify import locate

    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        trials = run_every_fault(cell, folder, seed, coverage=coverage)
    except InputError as exc:
        _bad_input(exc, "krlgen verify: nothing verified")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    rows = [t.as_json() for t in trials]
    if report_dir:
        out = Path(report_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "faults.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = _coverage(folder, trials, report_dir, as_json) if coverage else None
    if as_json:
        document = rows if lines is None else {"faults": rows, "coverage": lines}
        click.echo(json.dumps(document, indent=1))
    else:
        click.echo(fault_table(trials))
        for line in lines or []:
            click.echo(line)
    sys.exit(0 if all(t.handled for t in trials) else EXIT_REFUSED)


def _coverage(folder: Path, runs: list, report_dir: str | None, as_json: bool):
    """The coverage of the program in `folder` over `runs` (verdicts, a sweep's trial results,
    the fault trials of --faults all): its JSON object with --json, else its summary lines; with
    --report the annotated listings too."""
    from verifier import coverage
    from verifier.verify import program_tree

    counted = coverage.runs_counted(runs)
    files = coverage.coverage_of(program_tree(folder), coverage.merge(runs))
    if report_dir:
        coverage.write_listings(Path(report_dir), files, counted)
    return coverage.as_json(files, counted) if as_json else coverage.summary(files, counted)


def _verify_sweep(
    krc,
    cell_file,
    seed,
    as_json,
    report_dir,
    trials,
    vary,
    jobs,
    only_trial,
    coverage=False,
    faults=None,
):
    import json

    from verifier.sweep import conditions_of, parse_vary, sweep, table
    from verifier.verify import locate

    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        conditions = conditions_of(cell, parse_vary(vary))
    except InputError as exc:
        _bad_input(exc, "krlgen verify: nothing verified")
    import tempfile

    from verifier.sweep import programs_for

    workdir = Path(tempfile.mkdtemp(prefix="krlgen-sweep-"))
    notes += programs_for(conditions, cell, workdir)
    faults = tuple(cell.faults.active) if faults is None else faults
    if faults:
        notes.append(f"every trial has the faults {', '.join(faults)} injected")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    if only_trial is not None and only_trial >= trials > 1:
        _fail(f"krlgen verify: --trial {only_trial} is not one of the {trials} trials")
    jobs = jobs or os.cpu_count() or 1
    sweep(
        conditions,
        folder,
        trials,
        seed,
        jobs,
        progress=not as_json,
        only_trial=only_trial,
        coverage=coverage,
        faults=faults,
    )
    summaries = [c.summary() for c in conditions]
    every = [r for c in conditions for r in c.results]
    lines = None
    if coverage:
        from verifier.coverage import same_program

        # A condition that ran a rebuilt program with other .src text is not the tree's coverage.
        own = [c.folder is None or same_program(c.folder, folder) for c in conditions]
        for c in (c for c, ok in zip(conditions, own) if not ok):
            vary_text = ", ".join(f"{k}={v}" for k, v in c.vary.items())
            click.echo(f"note: {vary_text} ran a rebuilt .src: not in the coverage", err=True)
        counted = [r for r in every if own[r.condition]]
        lines = _coverage(folder, counted, report_dir, as_json)
    if report_dir:
        from dataclasses import asdict

        out = Path(report_dir)
        out.mkdir(parents=True, exist_ok=True)
        # One row of results per trial; the lines run are in the coverage (DIR/coverage/).
        rows = [
            {
                "vary": conditions[r.condition].vary,
                **{k: v for k, v in asdict(r).items() if k != "lines_run"},
            }
            for r in every
        ]
        (out / "trials.json").write_text(json.dumps(rows, indent=1) + "\n")
        from verifier.report import write_sweep_pictures

        write_sweep_pictures(out, conditions)
        with open(out / "trials.csv", "w", encoding="utf-8") as f:
            f.write(
                "condition,vary,trial,seed,outcome,program_result,agrees,silent_failure,"
                "cycle_time_s,error_eta_mm,error_xi_mm,crash\n"
            )
            for r in every:
                e = r.grasp_error_mm or {}
                vary_text = ";".join(f"{k}={v}" for k, v in conditions[r.condition].vary.items())
                f.write(
                    f"{r.condition},{vary_text},{r.trial},{r.seed},{r.outcome or ''},"
                    f"{'' if r.program_result is None else r.program_result},{r.agrees},"
                    f"{r.silent_failure},{r.cycle_time_s or ''},{e.get('eta', '')},"
                    f"{e.get('xi', '')},{(r.crash or '').replace(',', ';')}\n"
                )
    if as_json:
        shown = trials if only_trial is None else 1
        document = {"seed": seed, "trials": shown, "conditions": summaries}
        if lines is not None:
            document["coverage"] = lines
        click.echo(json.dumps(document, indent=1))
    else:
        click.echo(table(conditions, trials if only_trial is None else 1))
        for line in lines or []:
            click.echo(line)
    import shutil

    shutil.rmtree(workdir, ignore_errors=True)
    bad = any(r.outcome is None or r.silent_failure for r in every)
    sys.exit(EXIT_REFUSED if bad else 0)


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

    from krlgen.cell import load_cell
    from verifier.tune import trials_needed
    from verifier.tune import tune as find

    if trials is not None and trials < trials_needed(target):
        _fail(
            f"krlgen tune: {trials} trials cannot show a lower 95 % bound of {target:g} even if "
            f"all succeed; use at least {trials_needed(target)}"
        )
    try:
        cell = load_cell(cell_file)
        best, own, steps = find(cell, target, trials, seed, jobs or os.cpu_count() or 1, highest)
    except InputError as exc:
        _bad_input(exc, f"krlgen tune: {cell_file}: not tuned")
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
