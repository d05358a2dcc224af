"""The parts of `krlgen verify` beyond one trial: a Monte Carlo sweep (--trials, --vary), every
fault once (--faults all) and the KRL line coverage over their runs (--coverage)."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import NoReturn

import click

from krlgen.cli.errors import bad_input, end, fail, finish, written
from krlgen.model.diagnostics import InputError


def fault_names(values: tuple[str, ...]) -> tuple[str, ...] | None:
    """The --fault values as fault names (kebab or snake case; `none` for none); None when the
    option is not given (the cell file's faults.active then)."""
    if not values:
        return None
    from krlgen.model.cell import FAULT_NAMES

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


def scheduler_of(command: str, jobs: int | None, scheduler: str | None) -> str | None:
    """The scheduler the trials go to: --scheduler, or $KRLGEN_SCHEDULER unless --jobs asks for
    local processes; None for local processes. Both options given is a usage error."""
    if not scheduler:
        return None
    if jobs is None:
        return scheduler
    source = click.get_current_context().get_parameter_source("scheduler")
    if source is click.core.ParameterSource.COMMANDLINE:
        fail(
            f"krlgen {command}: --jobs runs the trials in local processes, --scheduler on a "
            "cluster: give one of them"
        )
    return None


@contextmanager
def cluster(command: str, address: str | None):
    """The client of the cluster at `address` for the block (None: local processes); a
    scheduler that cannot be reached, or workers that cannot run the trials, end the command with
    one line naming --scheduler, exit 2."""
    if address is None:
        yield None
        return
    from verifier.experiments.cluster import ClusterError, connected

    try:
        with connected(address) as client:
            if not client.scheduler_info().get("workers"):
                click.echo(f"note: {address} has no workers yet: the trials wait for one", err=True)
            yield client
    except ClusterError as exc:
        fail(f"krlgen {command}: --scheduler: {exc}")


def verify_commissioning(krc, cell_file, seed, as_json):
    """--commissioning: the stages one line each (or JSON); exit 1 when a stage did not pick
    the cable, failed silently or broke a safety property."""
    import json

    from verifier.experiments.commissioning import commissioning, table
    from verifier.trial.verify import locate

    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        stages = commissioning(cell, folder, seed)
    except InputError as exc:
        bad_input(exc, "krlgen verify: nothing verified")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    if as_json:
        click.echo(json.dumps({"seed": seed, "stages": [s.as_json() for s in stages]}, indent=1))
    else:
        for line in table(stages):
            click.echo(line)
    finish(all(s.passed for s in stages))


def verify_every_fault(
    krc, cell_file, seed, as_json, report_dir, coverage, operation=None, scheduler=None
):
    """--faults all: each fault alone, once with `seed`, judged; exit 1 when one was not
    handled (a silent failure, a runtime error of the program, a result the fault does not
    allow, a crashed trial) or broke a safety property. With `scheduler` (an address) the trials run on that cluster."""
    import json

    from verifier.experiments.fault_runs import fault_table, run_every_fault
    from verifier.experiments.sweep import cell_with
    from verifier.trial.verify import locate

    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        if operation:
            cell = cell_with(cell, operation)
        with cluster("verify", scheduler) as client:
            trials = run_every_fault(cell, folder, seed, cluster=client, coverage=coverage)
    except InputError as exc:
        bad_input(exc, "krlgen verify: nothing verified")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    rows = [t.as_json() for t in trials]
    measured = program_coverage(folder, trials) if coverage else None
    lines = coverage_lines(measured, as_json) if coverage else None
    if as_json:
        document = rows if lines is None else {"faults": rows, "coverage": lines}
        click.echo(json.dumps(document, indent=1))
    else:
        click.echo(fault_table(trials))
        for line in lines or []:
            click.echo(line)

    def write() -> None:
        out = Path(report_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "faults.json").write_text(json.dumps(rows, indent=1) + "\n")
        if coverage:
            write_coverage(report_dir, measured)

    written(report_dir, write)
    finish(passed=all(t.handled and not t.broken for t in trials))


def program_coverage(folder: Path, runs: list) -> tuple:
    """The coverage of the program in `folder` over `runs` (verdicts, a sweep's trial results,
    the fault trials of --faults all): (its files, the runs counted), measured once for the
    lines printed and the listings --report writes."""
    from verifier.trial import coverage
    from verifier.trial.verify import program_tree

    return coverage.coverage_of(program_tree(folder), coverage.merge(runs)), coverage.runs_counted(
        runs
    )


def coverage_lines(measured: tuple, as_json: bool):
    """The coverage's JSON object with --json, else its summary lines."""
    from verifier.trial import coverage

    return coverage.as_json(*measured) if as_json else coverage.summary(*measured)


def write_coverage(report_dir: str, measured: tuple) -> None:
    """The annotated listings, in DIR/coverage/."""
    from verifier.trial import coverage

    coverage.write_listings(Path(report_dir), *measured)


def opened_journal(folder: Path, study, resume: bool, total: int) -> tuple:
    """The study's journal in the report folder, and the trials it holds already: a new one
    (replacing any there) or, with `resume`, the one there reopened (a new one, with a note,
    where there is none). Another study's journal ends the command, exit 2."""
    from verifier.experiments import journal

    path = folder / journal.JOURNAL
    try:
        if not resume:
            return journal.start(path, study), []
        resumed = journal.resume(path, study)
    except journal.JournalError as exc:
        fail(f"krlgen verify: {exc}")
    if not resumed.found:
        click.echo(f"note: --resume: {path} holds no study yet: running all of it", err=True)
    else:
        if resumed.cut_short:
            click.echo(
                f"note: the last line of {path} was cut short (the study ended while writing "
                "it): its trial runs again",
                err=True,
            )
        done = len(resumed.finished)
        rest = f"running the other {total - done}" if done < total else "nothing left to run"
        click.echo(f"resumed: {done} of {total} trials already done ({path}), {rest}", err=True)
    return resumed.journal, resumed.finished


@contextmanager
def _interrupts_held():
    """Ctrl-C and SIGTERM wait until the block is done (where the platform can block signals):
    their handlers run as it ends."""
    import signal

    held = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def interrupted(exc: BaseException, done: int, total: int, journal) -> NoReturn:
    """Ctrl-C or SIGTERM ended the sweep: say how far it got and how to finish it; exit 130 or
    143 (128 + the signal), as a shell reports a process its signal ended."""
    import signal

    code = exc.code if isinstance(exc, SystemExit) else 128 + signal.SIGINT
    how = (
        f"; they are in {journal.path}: the same command with --resume runs the other "
        f"{total - done}"
        if journal is not None
        else ""
    )
    click.echo(f"krlgen verify: interrupted after {done} of {total} trials{how}", err=True)
    end(code)


def _broke(result) -> bool:
    """The trial broke a safety property (docs/properties.md)."""
    return any(m <= 0 for m in (result.margins or {}).values())


def replay_names(conditions: list) -> list[str]:
    """The file of each condition's replay of `--trial K --report`: `replay.gif` for one
    condition, else `replay_<n>_<key>=<value>_....gif` (the keys whose value differs between the
    conditions; n, the condition's number in trials.json, keeps them in the study's order)."""
    import re

    if len(conditions) == 1:
        return ["replay.gif"]
    common = {
        k for k, v in conditions[0].vary.items() if all(c.vary.get(k) == v for c in conditions)
    }
    width = len(str(len(conditions) - 1))
    names = []
    for n, c in enumerate(conditions):
        label = "_".join(f"{k}={v}" for k, v in c.vary.items() if k not in common)
        names.append(f"replay_{n:0{width}d}_{re.sub(r'[^A-Za-z0-9._=+-]', '_', label)}.gif")
    return names


def write_replays(folder: Path, conditions: list, recorders: dict) -> None:
    """The replay of each condition's recorded trial (`--trial K --report`) into `folder`."""
    from verifier.trial.report import write_replay

    for n, name in enumerate(replay_names(conditions)):
        recorder = recorders[n]
        if recorder.frames:  # a trial that crashed before its first tick has none
            write_replay(folder / name, recorder.frames, recorder.replay_every * recorder.tick_s)


def verify_sweep(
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
    model_uncertainty=False,
    operation=None,
    scheduler=None,
    resume=False,
):
    """--trials/--vary: the sweep's table (or JSON) and report; exit 1 when a trial crashed or
    failed silently, else 0. With `scheduler` (an address) the trials run on that cluster. With
    `report_dir` each trial goes into the study's journal as it finishes; with `resume` the
    trials the journal holds are taken from it, not run again."""
    import tempfile

    from verifier.experiments.sweep import cell_with, conditions_of, parse_vary, programs_for
    from verifier.trial.verify import locate

    try:
        cell, folder, notes = locate(Path(krc), cell_file)
        as_built = cell
        if operation:
            cell = cell_with(cell, operation)
        varied = parse_vary(vary)
        conditions = conditions_of(cell, varied)
    except InputError as exc:
        bad_input(exc, "krlgen verify: nothing verified")
    if only_trial is not None and only_trial >= trials > 1:
        fail(f"krlgen verify: --trial {only_trial} is not one of the {trials} trials")
    # The programs rebuilt for varied keys live only as long as the sweep: the folder goes on
    # every way out (a result, bad input, Ctrl-C, a crash); so does the cluster's client.
    with (
        cluster("verify", scheduler) as client,
        tempfile.TemporaryDirectory(prefix="krlgen-sweep-") as temporary,
    ):
        workdir = Path(temporary)
        notes += programs_for(conditions, cell, workdir)
        faults = tuple(cell.faults.active) if faults is None else faults
        if faults:
            notes.append(f"every trial has the faults {', '.join(faults)} injected")
        for note in notes:
            click.echo(f"note: {note}", err=True)
        jobs = jobs or os.cpu_count() or 1
        total = len(conditions) * (1 if only_trial is not None else trials)
        journal, finished = None, []
        if report_dir:
            from verifier.experiments.journal import Study, cell_digest, programs_digest

            study = Study(
                seed=seed,
                vary=[[key, values] for key, values in varied],
                trials=trials,
                trial=only_trial,
                faults=list(faults),
                model_uncertainty=model_uncertainty,
                coverage=coverage,
                operation=operation or {},
                cell=cell_digest(as_built),
                programs=programs_digest([c.folder or folder for c in conditions]),
            )
            journal, finished = opened_journal(Path(report_dir), study, resume, total)
        # --trial K --report: its trial of each condition recorded, for its replay
        recorders = None
        if report_dir and only_trial is not None:
            from verifier.trial.report import TrialRecorder

            recorders = {n: TrialRecorder(c.cell) for n, c in enumerate(conditions)}
        _run_sweep(
            conditions,
            folder,
            trials,
            seed,
            jobs,
            journal,
            finished,
            total,
            progress=not as_json,
            only_trial=only_trial,
            coverage=coverage,
            faults=faults,
            model_uncertainty=model_uncertainty,
            cluster=client,
            recorders=recorders,
        )
        every = [r for c in conditions for r in c.results]
        measured = _sweep_coverage(conditions, folder, every) if coverage else None
        _show_sweep(conditions, seed, trials, only_trial, measured, as_json)
        written(
            report_dir,
            lambda: _write_sweep_report(Path(report_dir), conditions, every, measured, recorders),
        )
        finish(passed=not any(r.outcome is None or r.silent_failure or _broke(r) for r in every))


def _run_sweep(conditions, folder, trials, seed, jobs, journal, finished, total, **options):
    """The sweep's trials, each kept in the journal as it arrives; a Ctrl-C or SIGTERM ends the
    command with the count the journal holds."""
    from verifier.experiments.journal import JournalError
    from verifier.experiments.sweep import Terminated, sweep

    arrived = [len(finished)]

    def keep(result) -> None:
        # The journal's line and the count the interrupt message reports go together: a
        # Ctrl-C between the two (just as a trial's line appears, when someone watching the
        # journal reacts) said one trial fewer than the journal holds.
        with _interrupts_held():
            if journal is not None:
                journal.append(result)
            arrived[0] += 1

    try:
        sweep(conditions, folder, trials, seed, jobs, finished=finished, arrived=keep, **options)
    except JournalError as exc:
        fail(f"krlgen verify: {exc}")
    except (KeyboardInterrupt, Terminated) as exc:
        interrupted(exc, arrived[0] if journal is None else journal.held, total, journal)
    finally:
        if journal is not None:
            journal.close()


def _sweep_coverage(conditions, folder, every):
    """--coverage: the tree's lines the trials ran; a condition that ran a rebuilt program with
    other .src text is not the tree's coverage (a note says so)."""
    from verifier.trial.coverage import same_program

    own = [c.folder is None or same_program(c.folder, folder) for c in conditions]
    for c in (c for c, ok in zip(conditions, own) if not ok):
        vary_text = ", ".join(f"{k}={v}" for k, v in c.vary.items())
        click.echo(f"note: {vary_text} ran a rebuilt .src: not in the coverage", err=True)
    return program_coverage(folder, [r for r in every if own[r.condition]])


def _show_sweep(conditions, seed, trials, only_trial, measured, as_json) -> None:
    """The sweep's table (with the best conditions of a grid) or its JSON, and the coverage."""
    import json

    from verifier.experiments.sweep import table

    shown = trials if only_trial is None else 1
    lines = None if measured is None else coverage_lines(measured, as_json)
    if as_json:
        document = {"seed": seed, "trials": shown, "conditions": [c.summary() for c in conditions]}
        if lines is not None:
            document["coverage"] = lines
        click.echo(json.dumps(document, indent=1))
        return
    click.echo(table(conditions, shown))
    if len(conditions) > 1 and only_trial is None:
        from verifier.experiments.maps import best_table

        click.echo(best_table(conditions))
    for line in lines or []:
        click.echo(line)


def _write_sweep_report(out: Path, conditions, every, measured, recorders) -> None:
    """--report DIR of a sweep: trials.json, trials.csv, the pictures, maps, replays, coverage."""
    import json
    from dataclasses import asdict

    from verifier.experiments.maps import write_maps
    from verifier.trial.report import write_sweep_pictures

    out.mkdir(parents=True, exist_ok=True)
    if measured is not None:
        write_coverage(out, measured)
    # One row of results per trial; the lines run are in the coverage (DIR/coverage/).
    rows = [
        {
            "vary": conditions[r.condition].vary,
            **{k: v for k, v in asdict(r).items() if k != "lines_run"},
        }
        for r in every
    ]
    (out / "trials.json").write_text(json.dumps(rows, indent=1) + "\n")
    write_sweep_pictures(out, conditions)
    if recorders:
        write_replays(out, conditions, recorders)
    write_maps(out, conditions)  # a study of two keys or more: a map per pair
    with open(out / "trials.csv", "w", encoding="utf-8") as f:
        f.write(
            "condition,vary,trial,seed,outcome,program_result,agrees,silent_failure,"
            "cycle_time_s,error_eta_mm,error_xi_mm,crash,properties_broken\n"
        )
        for r in every:
            e = r.grasp_error_mm or {}
            vary_text = ";".join(f"{k}={v}" for k, v in conditions[r.condition].vary.items())
            f.write(
                f"{r.condition},{vary_text},{r.trial},{r.seed},{r.outcome or ''},"
                f"{'' if r.program_result is None else r.program_result},{r.agrees},"
                f"{r.silent_failure},{r.cycle_time_s or ''},{e.get('eta', '')},"
                f"{e.get('xi', '')},{(r.crash or '').replace(',', ';')},"
                f"{';'.join(n for n, m in (r.margins or {}).items() if m <= 0)}\n"
            )
