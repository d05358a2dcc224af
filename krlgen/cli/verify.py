"""`krlgen verify [KRC/]`: what `krlgen build` wrote, run against the simulated cell and judged:
one trial here; sweeps, every fault and coverage in krlgen.cli.sweeps."""

from __future__ import annotations

import os
from pathlib import Path

import click

from krlgen.cli import options
from krlgen.cli.errors import bad_input, fail, finish, unreachable_start, written
from krlgen.cli.sweeps import (
    coverage_lines,
    fault_names,
    program_coverage,
    scheduler_of,
    verify_every_fault,
    verify_sweep,
    write_coverage,
)
from krlgen.model.diagnostics import InputError
from verifier.controller.values import KrlRuntimeError


@click.command("verify")
@click.argument("krc", default="KRC", required=False, metavar="[KRC/]")
@options.cell("The cell to verify against (default: the one the manifest names).")
@options.seed("Draws the cable's place, shape and surface, and B1's pulses and noise.")
@options.as_json
@options.report("Write verdict.json, events.csv, timeline.png and views of the cell (view_*.png).")
@click.option(
    "--gui",
    is_flag=True,
    help="Show the cell in PyBullet's window (needs a display), in real time.",
)
@options.trials("Run N randomised trials per condition and count S, f and U.")
@click.option(
    "--vary",
    multiple=True,
    metavar="KEY=V1,V2,...",
    help="A cell-file key and its values, one condition each; several make a grid.",
)
@options.jobs
@options.scheduler
@click.option(
    "--trial",
    "only_trial",
    type=click.IntRange(0, None),
    default=None,
    metavar="K",
    help="Replay trial K of the sweep with this --seed and --vary, alone.",
)
@click.option(
    "--resume",
    is_flag=True,
    help="Finish the sweep whose journal is in --report DIR (DIR/trials.jsonl, written as its "
    "trials finish): run only the trials it has not finished.",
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
@options.model_uncertainty
@click.option(
    "--faults",
    "every_fault",
    type=click.Choice(["all"]),
    default=None,
    help="Run each fault alone, once with --seed, and judge whether the program handled it.",
)
@options.mode
@options.override
@options.stop
@click.option(
    "--commissioning",
    is_flag=True,
    help="Run the tree as it is brought into service: T1 at 10 % and at 100 %, then AUT, each "
    "with an operator stop at a seeded moment; one line per stage.",
)
@click.option(
    "--scenario",
    "scenario_file",
    type=click.Path(),
    metavar="FILE",
    help="Replay the trial a scenario file gives (a counterexample `krlgen falsify` wrote, or "
    "one written by hand: docs/properties.md), with its seed, cable and operator.",
)
def command(
    krc: str,
    cell_file: str | None,
    seed: int,
    as_json: bool,
    report_dir: str | None,
    gui: bool,
    trials: int | None,
    vary: tuple[str, ...],
    jobs: int | None,
    scheduler: str | None,
    only_trial: int | None,
    resume: bool,
    coverage: bool,
    fault_names: tuple[str, ...] | None,
    model_uncertainty: bool,
    every_fault: str | None,
    mode: str | None,
    override: int | None,
    stops: tuple[tuple[float, float], ...],
    commissioning: bool,
    scenario_file: str | None,
) -> None:
    """Run what `krlgen build` wrote against the simulated cell and judge the pick (one trial, or
    a Monte Carlo sweep with --trials, or every fault once with --faults all)."""
    import json

    from krlgen.cli.sweeps import verify_commissioning
    from krlgen.generate.output import read_manifest
    from verifier.controller.kinematics import KinematicsError
    from verifier.trial.verify import human, locate, trial, write_report

    # --mode, --override, --stop: the cell file's operation section, for every trial
    operation: dict = {}
    if mode is not None:
        operation["operation.mode"] = mode
    if override is not None:
        operation["operation.override"] = override
    if stops:
        operation["operation.stops"] = [{"at": a, "duration": d} for a, d in stops]
    swept = trials is not None or vary or only_trial is not None or model_uncertainty
    if resume:
        if not swept or every_fault or commissioning:
            fail(
                "krlgen verify: --resume finishes an interrupted sweep (--trials, --vary, "
                "--model-uncertainty): not one trial, --faults all or --commissioning"
            )
        if only_trial is not None:
            fail("krlgen verify: --trial K runs one trial of each condition: nothing to resume")
        if not report_dir:
            fail(
                "krlgen verify: --resume needs --report DIR: the sweep's journal is "
                "DIR/trials.jsonl"
            )
    scenario = None
    if scenario_file is not None:
        if swept or every_fault or commissioning or operation or fault_names is not None:
            fail(
                "krlgen verify: --scenario replays one trial as the file gives it: not with "
                "--trials, --vary, --trial, --model-uncertainty, --fault(s), --commissioning, "
                "--mode, --override or --stop"
            )
        if click.get_current_context().get_parameter_source("seed").name == "COMMANDLINE":
            fail("krlgen verify: --scenario replays the file's seed: not with --seed")
        from verifier.trial.scenario import load_scenario

        try:
            scenario = load_scenario(Path(scenario_file))
        except InputError as exc:
            bad_input(exc, "krlgen verify: nothing verified")
        seed = scenario.seed
    if commissioning:
        if swept or every_fault or fault_names is not None or gui or operation:
            fail(
                "krlgen verify: --commissioning runs its own stages: not with --trials, --vary, "
                "--trial, --model-uncertainty, --fault(s), --gui, --mode, --override or --stop"
            )
        verify_commissioning(krc, cell_file, seed, as_json)
    if every_fault:
        if fault_names is not None or swept or gui:
            fail(
                "krlgen verify: --faults all runs each fault alone, once: not with --fault, "
                "--trials, --vary, --trial, --model-uncertainty or --gui"
            )
        verify_every_fault(
            krc,
            cell_file,
            seed,
            as_json,
            report_dir,
            coverage,
            operation,
            scheduler=scheduler_of("verify", jobs, scheduler),
        )
    if swept:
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
            model_uncertainty=model_uncertainty,
            operation=operation,
            scheduler=scheduler_of("verify", jobs, scheduler),
            resume=resume,
        )
    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        if operation:
            from verifier.experiments.sweep import cell_with

            cell = cell_with(cell, operation)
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
            cell,
            folder,
            seed,
            gui=gui,
            recorder=recorder,
            coverage=coverage,
            faults=injected,
            scenario=scenario,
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
    measured = program_coverage(folder, [verdict]) if coverage else None
    lines = coverage_lines(measured, as_json) if coverage else None
    # With faults injected, passing means ending with a result the faults demand, not picking.
    # Passing is picking, the program saying so, and every safety property held.
    passed = verdict.outcome == "S" and verdict.agrees and all(p.held for p in verdict.properties)
    if injected:  # and every safety property held, faults or none
        handled, why = judge(injected, verdict, cell)
        passed = handled and all(p.held for p in verdict.properties)
    if as_json:
        out = verdict.as_json()
        if injected:
            out["faults"] = {"names": [f.name for f in injected], "handled": handled, "why": why}
        if lines is not None:
            out["coverage"] = lines
        click.echo(json.dumps(out, indent=1))
    else:
        click.echo(human(verdict))
        if injected:
            click.echo("faults: " + "; ".join(f"{f.name} ({f.what})" for f in injected))
            click.echo(f"handled: {'yes' if handled else 'NO'}, {why}")
        for line in lines or []:
            click.echo(line)
        if verdict.error is not None:  # where the program stopped, as `krlgen run` says it
            error = verdict.error
            column = f":{error['column']}" if error["column"] else ""
            where = f"{error['file']}:{error['line']}{column}: " if error["file"] else ""
            click.echo(f"{where}error: {error['message']}", err=True)

    def write() -> None:
        write_report(Path(report_dir), verdict, recorder)
        if coverage:
            write_coverage(report_dir, measured)

    written(report_dir, write)
    finish(passed)
