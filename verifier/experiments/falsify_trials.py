"""The trials of `krlgen falsify` (verifier.experiments.falsify): one scenario run against the
physical cell and its properties' margins, run here, in local worker processes or on a
dask.distributed cluster, and journaled as they finish so that `--resume` runs only the rest.

The journal (`--report DIR/falsify.jsonl`) has a header line of what defines the search (the
seed, the budget, the strategy, the properties, the cell, the program and the model's code) and
a line per trial: its number, why it ran, its scenario and its margins. The search is
deterministic given its header, so a resumed search asks for the same trials in the same order,
and takes those the journal holds from it (checking that each is the trial it asks for).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Self

from krlgen import __version__
from krlgen.model.cell import Cell
from verifier.experiments.journal import (
    Journal,
    JournalError,
    cell_digest,
    create,
    model_digest,
    programs_digest,
    reopen,
)
from verifier.trial.scenario import Scenario

JOURNAL = "falsify.jsonl"
FORMAT = "krlgen falsify journal 1"


@dataclass
class Margins:
    """A trial's result as the search needs it: each property's margin, where and why."""

    margins: dict[str, float] | None
    lines: dict[str, str | None] | None = None
    whys: dict[str, str] | None = None
    at_s: dict[str, float | None] | None = None
    outcome: str | None = None
    program_result: str | None = None
    cycle_time_s: float | None = None
    crash: str | None = None


@dataclass(frozen=True)
class ScenarioJob:
    """One trial to run: the cell as built, its program (a folder here, or its files as data on
    a cluster: verifier.experiments.cluster.ProgramFiles) and the scenario."""

    cell: Cell
    program: object
    scenario: Scenario


def run_scenario(job: ScenarioJob) -> Margins:
    """The trial of `job`; a crash is caught and said, not raised."""
    from verifier.experiments.cluster import ProgramFiles, program_folder
    from verifier.trial.verify import trial

    program = job.program
    folder = program_folder(program) if isinstance(program, ProgramFiles) else Path(program)
    try:
        verdict = trial(job.cell, folder, job.scenario.seed, scenario=job.scenario)
    except Exception as exc:  # noqa: BLE001 - a crashing trial must not end the search
        from verifier.experiments.sweep import crash_text

        return Margins(None, crash=crash_text(exc))
    props = verdict.properties
    return Margins(
        margins={p.name: p.margin for p in props},
        lines={p.name: p.line for p in props},
        whys={p.name: p.why for p in props},
        at_s={p.name: p.at_s for p in props},
        outcome=verdict.outcome,
        program_result=verdict.program_result_name,
        cycle_time_s=verdict.cycle_time_s,
    )


class Runner:
    """Runs a falsifier's batches: in this process (`jobs` 1), in `jobs` worker processes, or on
    `client`'s cluster; each trial journaled as it finishes when a journal is given; trials the
    journal already held (`done`, by number) are not run again. `arrived(n)` after each."""

    def __init__(
        self,
        cell: Cell,
        folder: Path,
        jobs: int = 1,
        client=None,
        journal: FalsifyJournal | None = None,
        done: dict[int, tuple[dict, Margins]] | None = None,
        arrived: Callable[[int], None] | None = None,
    ):
        self.cell, self.folder, self.jobs, self.client = cell, folder, jobs, client
        self.journal = journal
        self.done = done or {}
        self.arrived = arrived
        self._workers = None
        self._program = None

    def __enter__(self) -> Self:
        if self.client is None and self.jobs > 1:
            from verifier.experiments.sweep import Workers

            self._workers = Workers(self.jobs).__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._workers is not None:
            self._workers.__exit__(*exc)

    def run(self, batch: list) -> list[Margins]:
        """The results of the batch's trials (falsify.Tried), in its order."""
        results: list[Margins | None] = [None] * len(batch)
        work = []
        for n, tried in enumerate(batch):
            held = self.done.get(tried.index)
            if held is not None:
                data, margins = held
                if data != tried.scenario.as_data():
                    raise JournalError(
                        f"--resume: trial {tried.index} of the journal is not the one this "
                        "search runs: the journal is another search's or damaged; run without "
                        "--resume to start it over"
                    )
                results[n] = margins
                self._arrive(tried.index)
            else:
                work.append(n)

        def keep(k: int, result: Margins) -> None:
            n = work[k]
            results[n] = result
            if self.journal is not None:
                self.journal.trial(batch[n], result)
            self._arrive(batch[n].index)

        jobs = [self._job(batch[n].scenario) for n in work]
        if not jobs:
            pass
        elif self.client is not None:
            from verifier.experiments.cluster import run_falsify_trials

            run_falsify_trials(jobs, [batch[n].index for n in work], self.client, keep)
        elif self._workers is not None and len(jobs) > 1:
            self._workers.run(run_scenario, jobs, keep)
        else:
            for k, job in enumerate(jobs):
                keep(k, run_scenario(job))
        return results

    def _job(self, scenario: Scenario) -> ScenarioJob:
        if self.client is not None:
            from verifier.experiments.cluster import program_files

            if self._program is None:
                self._program = program_files(self.folder)
            return ScenarioJob(self.cell, self._program, scenario)
        return ScenarioJob(self.cell, self.folder, scenario)

    def _arrive(self, index: int) -> None:
        if self.arrived is not None:
            self.arrived(index)


# --- the journal ----------------------------------------------------------------------------


def header(cell: Cell, folder: Path, seed: int, budget: int, strategy: str, properties) -> dict:
    """What defines a search: two searches that agree on all of it run the same trials."""
    return {
        "journal": FORMAT,
        "krlgen": __version__,
        "seed": seed,
        "budget": budget,
        "strategy": strategy,
        "properties": list(properties),
        "cell": cell_digest(cell),
        "programs": programs_digest([folder]),
        "model": model_digest(),
    }


class FalsifyJournal(Journal):
    """The journal of a search: `trial` writes one trial's line at once."""

    def trial(self, tried, result: Margins) -> None:
        line = {
            "index": tried.index,
            "kind": tried.kind,
            "scenario": tried.scenario.as_data(),
            "result": asdict(result),
        }
        self._write((json.dumps(line) + "\n").encode())
        self.held += 1


def start_journal(path: Path, head: dict) -> FalsifyJournal:
    """A new journal at `path` (a search there before starts over)."""
    return create(path, head, FalsifyJournal)


_RESULT_FIELDS = {f.name for f in fields(Margins)}


def resume_journal(
    path: Path, head: dict
) -> tuple[FalsifyJournal, dict[int, tuple[dict, Margins]]]:
    """The journal at `path` reopened: the trials it holds by number (their scenario's data and
    result), checked to be this search's; a new journal where there is none yet."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return start_journal(path, head), {}
    except OSError as exc:
        raise JournalError(f"--resume: cannot read {path} ({exc.strerror or exc})") from None
    *lines, partial = data.split(b"\n")
    if not lines:
        return start_journal(path, head), {}
    there = _json(lines[0])
    if not isinstance(there, dict) or there.get("journal") != FORMAT:
        raise JournalError(
            f"--resume: {path}:1: not the journal of a krlgen falsify search; run without "
            "--resume to start it over"
        )
    differ = [key for key in head if there.get(key) != head[key]]
    if differ:
        raise JournalError(
            f"--resume: {path} is the journal of another search (its {', '.join(differ)} "
            "differ); run without --resume to start it over"
        )
    done: dict[int, tuple[dict, Margins]] = {}
    for n, line in enumerate(lines[1:], 2):
        row = _json(line)
        result = row.get("result") if isinstance(row, dict) else None
        index = row.get("index") if isinstance(row, dict) else None
        if (
            not isinstance(index, int)
            or isinstance(index, bool)
            or not isinstance(row.get("scenario"), dict)
            or not isinstance(result, dict)
            or set(result) != _RESULT_FIELDS
        ):
            raise JournalError(f"--resume: {path}:{n}: not a trial of a search: it is damaged")
        if index in done:
            raise JournalError(f"--resume: {path}:{n}: trial {index} is in it twice")
        done[index] = (row["scenario"], Margins(**result))
    journal = reopen(path, data, partial, FalsifyJournal)
    journal.held = len(done)
    return journal, done


def _json(line: bytes):
    try:
        return json.loads(line)
    except ValueError:
        return None
