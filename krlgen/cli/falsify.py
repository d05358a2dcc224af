"""`krlgen falsify [KRC/]`: a search over the cell's envelope and the operator's actions for the
trial that breaks a safety property (verifier.experiments.falsify); each one broken is shrunk
towards the nominal cell and written as a scenario file that `krlgen verify --scenario` replays."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path
from typing import NoReturn

import click

from krlgen.cli import options
from krlgen.cli.errors import bad_input, end, fail, finish, written
from krlgen.model.diagnostics import InputError


def _properties(ctx, param, values):
    from verifier.trial.properties import PROPERTIES

    for value in values:
        if value not in PROPERTIES:
            raise click.BadParameter(
                f"{value!r} is no property; the properties are {', '.join(PROPERTIES)}"
            )
    return tuple(dict.fromkeys(values))


@click.command("falsify")
@click.argument("krc", default="KRC", required=False, metavar="[KRC/]")
@options.cell("The cell, with its envelope, to search (default: the one the manifest names).")
@options.seed("Seeds the search and every trial's remaining draws (B1's pulses and noise).")
@click.option(
    "--budget",
    type=click.IntRange(1, 100_000),
    default=500,
    show_default=True,
    metavar="N",
    help="Trials the search may run (shrinking a counterexample comes on top).",
)
@click.option(
    "--property",
    "properties",
    multiple=True,
    callback=_properties,
    metavar="NAME",
    help="Search for a break of this property only (repeatable; default: all of them).",
)
@click.option(
    "--strategy",
    type=click.Choice(["guided", "uniform"]),
    default="guided",
    show_default=True,
    help="guided: CMA-ES on the margins, with restarts and uniform draws; uniform: uniform "
    "draws only (the baseline the search must beat).",
)
@options.jobs
@options.scheduler
@options.as_json
@options.report(
    "Write the journal (falsify.jsonl, as trials finish), falsify.json and a scenario file "
    "per property broken (counterexample_<property>.yaml)."
)
@click.option(
    "--resume",
    is_flag=True,
    help="Finish the search whose journal is in --report DIR: the trials it holds are not run "
    "again.",
)
def command(
    krc: str,
    cell_file: str | None,
    seed: int,
    budget: int,
    properties: tuple[str, ...],
    strategy: str,
    jobs: int | None,
    scheduler: str | None,
    as_json: bool,
    report_dir: str | None,
    resume: bool,
) -> None:
    """Search the cell's envelope (plug window, cable, other objects, start pose, velocities,
    the operator's mode, override, override changes and stops) for the trial that breaks a
    safety property. Exit 1 when one broke, 0 when none did in the budget (a search, not a
    proof), 2 for bad input."""
    from krlgen.cli.sweeps import cluster, scheduler_of
    from verifier.experiments import falsify_trials
    from verifier.experiments.falsify import SEARCHED, Falsifier, search
    from verifier.experiments.journal import JournalError
    from verifier.experiments.sweep import Terminated, sigterm_raises
    from verifier.trial.verify import locate

    if resume and not report_dir:
        fail(
            "krlgen falsify: --resume needs --report DIR: the search's journal is DIR/falsify.jsonl"
        )
    try:
        cell, folder, notes = locate(Path(krc), cell_file)
    except InputError as exc:
        bad_input(exc, "krlgen falsify: nothing searched")
    for note in notes:
        click.echo(f"note: {note}", err=True)
    searched = properties or SEARCHED
    falsifier = Falsifier(cell, seed, budget, searched, strategy)
    if not as_json:
        click.echo(
            f"searching {falsifier.space.n} dimensions of the envelope, {budget} trials, "
            f"seed {seed}, {strategy}:"
        )
        for line in falsifier.space.describe():
            click.echo(f"  {line}")
    journal, done = None, {}
    if report_dir:
        head = falsify_trials.header(cell, folder, seed, budget, strategy, searched)
        journal, done = _opened_journal(Path(report_dir), head, resume)
    show = not as_json and sys.stderr.isatty()
    count = [0]

    def arrived(index: int) -> None:
        count[0] += 1
        if show:
            broken = [n for n, f in falsifier.findings.items() if f.broken]
            state = f", broken: {', '.join(broken)}" if broken else ""
            sys.stderr.write(f"\r{count[0]} trials{state}   ")
            sys.stderr.flush()

    address = scheduler_of("falsify", jobs, scheduler)
    try:
        with sigterm_raises(), cluster("falsify", address) as client:
            local = 1 if client is not None else min(jobs or os.cpu_count() or 1, budget)
            runner = falsify_trials.Runner(cell, folder, local, client, journal, done, arrived)
            with runner:
                report = search(falsifier, runner.run)
    except JournalError as exc:
        fail(f"krlgen falsify: {exc}")
    except (KeyboardInterrupt, Terminated) as exc:
        if show:
            sys.stderr.write("\n")
        _interrupted(exc, count[0], journal)
    finally:
        if journal is not None:
            journal.close()
    if show:
        sys.stderr.write("\n")
    document = report_json(report, falsifier)
    if as_json:
        click.echo(json.dumps(document, indent=1))
    else:
        for line in report_lines(report, krc, report_dir):
            click.echo(line)

    written(report_dir, lambda: _write_report(Path(report_dir), report, document, krc))
    finish(passed=not any(f.broken for f in report.findings.values()))


def _opened_journal(folder: Path, head: dict, resume: bool) -> tuple:
    """The search's journal in the report folder and the trials it holds: a new one, or with
    `resume` the one there reopened. Another search's journal ends the command, exit 2."""
    from verifier.experiments import falsify_trials
    from verifier.experiments.journal import JournalError

    path = folder / falsify_trials.JOURNAL
    try:
        if not resume:
            return falsify_trials.start_journal(path, head), {}
        journal, done = falsify_trials.resume_journal(path, head)
    except JournalError as exc:
        fail(f"krlgen falsify: {exc}")
    click.echo(f"resumed: {len(done)} trials already done ({path})", err=True)
    return journal, done


def _interrupted(exc: BaseException, count: int, journal) -> NoReturn:
    """Ctrl-C or SIGTERM ended the search: say how far it got (what the journal holds, the line
    being written counted) and how to go on; exit 130 or 143."""
    code = exc.code if isinstance(exc, SystemExit) else 128 + signal.SIGINT
    how = ""
    if journal is not None:
        count = journal.held
        how = f"; they are in {journal.path}: the same command with --resume goes on from there"
    click.echo(f"krlgen falsify: interrupted after {count} trials{how}", err=True)
    end(code)


def _write_report(out: Path, report, document: dict, krc: str) -> None:
    """A scenario file per counterexample, and falsify.json."""
    from verifier.trial.scenario import write_scenario

    for name, finding in report.findings.items():
        if finding.counterexample is not None:
            write_scenario(
                out / f"counterexample_{name}.yaml", _found(finding), _comment(finding, krc, out)
            )
    (out / "falsify.json").write_text(json.dumps(document, indent=1) + "\n")


def _found(finding):
    """The counterexample's scenario with what was found written in it, for the reader."""
    from dataclasses import replace

    from verifier.trial.properties import PROPERTIES

    tried = finding.counterexample
    margin = tried.result.margins[finding.name]
    unit = PROPERTIES[finding.name].unit
    return replace(
        tried.scenario,
        found={"property": finding.name, "margin": f"{margin:g} {unit}".strip()},
    )


def _comment(finding, krc: str, out: Path) -> str:
    tried = finding.counterexample
    result = tried.result
    lines = [
        f"krlgen falsify: a trial that breaks {finding.name}",
        f"{result.whys[finding.name]}",
    ]
    if result.lines.get(finding.name):
        at = result.at_s.get(finding.name)
        when = f" at {at:.2f} s" if at is not None else ""
        lines.append(f"running{when}: {result.lines[finding.name]}")
    lines.append(
        f"replay: krlgen verify {krc} --scenario {out / f'counterexample_{finding.name}.yaml'}"
    )
    return "\n".join(lines)


def report_lines(report, krc: str, report_dir: str | None) -> list[str]:
    """The search's result per property, as a robot programmer reads it."""
    from verifier.trial.properties import PROPERTIES

    lines = [f"{report.trials} trials searched, {report.shrink_trials} more to shrink"]
    for name, finding in report.findings.items():
        unit = PROPERTIES[name].unit
        smallest = "" if finding.smallest is None else f"{finding.smallest:g} {unit}".strip()
        if not finding.broken:
            scope = "" if finding.searched else ", not searched for"
            lines.append(
                f"{name}: none found in {report.trials} trials (a search, not a proof){scope}; "
                f"smallest margin {smallest}"
            )
            continue
        lines.append(
            f"{name}: BROKEN, first in trial {finding.first_broken}; smallest margin {smallest} "
            f"(trial {finding.smallest_at})"
        )
        tried = finding.counterexample
        if tried is None:
            lines.append(f"  (found on the way: --property {name} searches for it and shrinks it)")
            continue
        result = tried.result
        margin = result.margins[name]
        lines.append(
            f"  counterexample, shrunk in {finding.shrink_trials} trials (margin "
            f"{margin:g} {unit}".rstrip()
            + f"): {scenario_text(tried.scenario)}"
        )
        at = result.at_s.get(name)
        when = f" at {at:.2f} s" if at is not None else ""
        lines.append(f"  {result.whys[name]}{when}")
        if result.lines.get(name):
            lines.append(f"  running: {result.lines[name]}")
        if report_dir:
            path = Path(report_dir) / f"counterexample_{name}.yaml"
            lines.append(f"  replay: krlgen verify {krc} --scenario {path}")
    if report.crashed:
        first = report.crashed[0]
        lines.append(
            f"{len(report.crashed)} trials crashed (the first, trial {first.index}: "
            f"{first.result.crash})"
        )
    return lines


def scenario_text(s) -> str:
    """A scenario in one line."""
    parts = []
    if s.fixture_mm is not None:
        parts.append("plug at " + "/".join(f"{v:.1f}" for v in s.fixture_mm) + " mm")
    if s.diameter_mm is not None:
        parts.append(f"{s.diameter_mm:g} mm {s.surface or ''}".rstrip())
    if s.bend_deg is not None:
        parts.append(f"bend {s.bend_deg:g} deg")
    if any(s.start_offset_mm) or s.start_turn_deg:
        x, y, z = s.start_offset_mm
        parts.append(f"start off by {x:+g}/{y:+g}/{z:+g} mm, {s.start_turn_deg:+g} deg")
    if s.v_scan is not None:
        parts.append(f"V_S {s.v_scan:g} m/s")
    if s.v_feed is not None:
        parts.append(f"V_F {s.v_feed:g} m/s")
    if s.mode is not None:
        parts.append(f"{s.mode} at {s.override} %")
    for at, percent in s.override_changes:
        parts.append(f"override to {percent} % at {at:g} s")
    for at, duration in s.stops:
        parts.append(f"stopped at {at:g} s for {duration:g} s")
    return ", ".join(parts)


def report_json(report, falsifier) -> dict:
    """The search's result as `--json` prints it and falsify.json holds it."""
    findings = {}
    for name, f in report.findings.items():
        entry = {
            "searched": f.searched,
            "broken": f.broken,
            "smallest_margin": f.smallest,
            "smallest_at_trial": f.smallest_at,
            "first_broken_trial": f.first_broken,
            "counterexample": None,
        }
        if f.counterexample is not None:
            r = f.counterexample.result
            entry["counterexample"] = {
                "scenario": _found(f).as_data(),
                "margin": r.margins[name],
                "why": r.whys[name],
                "at_s": r.at_s[name],
                "line": r.lines[name],
                "shrink_trials": f.shrink_trials,
            }
        findings[name] = entry
    return {
        "seed": falsifier.seed,
        "budget": report.budget,
        "strategy": falsifier.strategy,
        "dimensions": falsifier.space.describe(),
        "trials": report.trials,
        "shrink_trials": report.shrink_trials,
        "crashed": [{"trial": t.index, "crash": t.result.crash} for t in report.crashed],
        "properties": findings,
    }
