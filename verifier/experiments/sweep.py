"""Monte Carlo verification: many seeded trials per condition, counted with honest intervals.

Trial K of condition C of a sweep with seed S draws its cell from a seed made of (S, C, K), so
`--trial K` replays it alone with the same result, whatever `--jobs` ran the sweep. A condition
is one combination of the `--vary KEY=V1,V2,...` values, applied to the cell file's keys and
validated like the file itself.
"""

from __future__ import annotations

import itertools
import math
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Self

import numpy as np
import yaml

from krlgen.model.cell import Cell
from krlgen.model.diagnostics import Finding, InputError
from verifier.trial.properties import PROPERTIES

OUTCOMES = ("S", "f", "U")


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a proportion (95 % by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # At 0 or n successes one bound is exactly 0 or 1; computed, it comes out a rounding error
    # off (2.8e-17 above the rate of 0), which made the report's error bars negative
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return (low, high)


def trial_seed(sweep_seed: int, condition: int, trial: int) -> int:
    """The cell's seed of trial `trial` of condition `condition`."""
    return int(np.random.SeedSequence([sweep_seed, condition, trial]).generate_state(1)[0])


def parse_vary(texts: tuple[str, ...]) -> list[tuple[str, list]]:
    """`KEY=V1,V2` options as (key, values); values are read as YAML scalars (`0.4`, `0.4 m/s`)."""
    out = []
    for text in texts:
        key, sep, values = text.partition("=")
        if not sep or not key.strip() or not values.strip():
            raise InputError([Finding("--vary", 1, 1, f"{text!r} is not KEY=V1,V2,...")])
        column = len(key) + 2  # where the first value starts in the option's text
        parsed = []
        for value in values.split(","):
            parsed.append(_vary_value(key.strip(), value.strip(), column))
            column += len(value) + 1
        out.append((key.strip(), parsed))
    return out


def _vary_value(key: str, text: str, column: int) -> object:
    """One value of a `--vary`, a YAML scalar; a list, a mapping or broken YAML is refused."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise InputError(
            [Finding("--vary", 1, column, f"{key}: the value {text!r} cannot be read ({problem})")]
        ) from None
    if value is None or isinstance(value, (dict, list)):
        raise InputError(
            [
                Finding(
                    "--vary",
                    1,
                    column,
                    f"{key}: {text!r} is not one value; give "
                    "numbers, quantities (0.4 m/s), true or false, separated by commas",
                )
            ]
        )
    return value


def cell_with(cell: Cell, changes: dict[str, object]) -> Cell:
    """`cell` with the given key paths set, validated again like a cell file."""
    from pydantic import ValidationError

    from krlgen.model.cell import consistency_problems

    # Only what the cell file said: a default stays a default (a laser B1 keeps its own spot)
    data = cell.model_dump(exclude_none=True, exclude_unset=True)
    for path, value in changes.items():
        node = data
        parts = path.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError([Finding("--vary", 1, 1, f"{path}: {part} is no section")])
        node[parts[-1]] = value
    try:
        varied = Cell.model_validate(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        where = ".".join(str(p) for p in first["loc"])
        raise InputError([Finding("--vary", 1, 1, f"{first['msg']}", where)]) from None
    problems = consistency_problems(varied)
    if problems:
        key, message = problems[0]
        raise InputError([Finding("--vary", 1, 1, message, ".".join(key))])
    return varied


@dataclass
class TrialResult:
    condition: int
    trial: int
    seed: int
    outcome: str | None  # None: the trial crashed
    program_result: int | None = None
    agrees: bool = False
    silent_failure: bool = False
    cycle_time_s: float | None = None
    grasp_error_mm: dict | None = None
    crash: str | None = None
    lines_run: dict | None = None  # with coverage: {file name: {line: n}} (verifier.trial.coverage)
    model: dict | None = None  # with --model-uncertainty: the parameters drawn for it
    # The safety properties' margins (verifier.trial.properties): 0 or less is broken.
    margins: dict | None = None


@dataclass
class Condition:
    vary: dict
    cell: Cell
    results: list[TrialResult] = field(default_factory=list)
    folder: Path | None = None  # the program it runs, when the varied keys change the program

    def summary(self) -> dict:
        done = [r for r in self.results if r.outcome is not None]
        n = len(done)
        counts = {o: sum(r.outcome == o for r in done) for o in OUTCOMES}
        errors = [r.grasp_error_mm for r in done if r.grasp_error_mm]
        cycle = [r.cycle_time_s for r in done if r.cycle_time_s is not None]

        def stats(values: list[float]) -> dict:
            # mean: the bias (a scan's latency shifts it along the scan, a scan back the other
            # way); mean_abs: how far off a grasp is on average, whichever way it scanned
            if not values:
                return {"mean": None, "mean_abs": None, "worst": None}
            return {
                "mean": float(np.mean(values)),
                "mean_abs": float(np.mean(np.abs(values))),
                "worst": float(np.max(np.abs(values))),
            }

        return {
            "vary": self.vary,
            "counts": counts,
            "rates": {o: (counts[o] / n if n else None) for o in OUTCOMES},
            "ci95": {o: list(wilson(counts[o], n)) for o in OUTCOMES},
            "silent_failures": sum(r.silent_failure for r in done),
            "crashed": [
                {"trial": r.trial, "seed": r.seed, "error": r.crash}
                for r in self.results
                if r.outcome is None
            ],
            "grasp_error_mm": {
                "eta": stats([e["eta"] for e in errors]),
                "xi": stats([e["xi"] for e in errors]),
            },
            "cycle_time_s": {
                "mean": float(np.mean(cycle)) if cycle else None,
                "max": float(np.max(cycle)) if cycle else None,
            },
            "properties": self._properties(done),
            **self._uncertainty(),
        }

    @staticmethod
    def _properties(done: list[TrialResult]) -> dict:
        """Per safety property: the trials that broke it and its smallest margin (which trial)."""
        out = {}
        for name in PROPERTIES:
            seen = [(r.margins[name], r.trial) for r in done if r.margins and name in r.margins]
            smallest = min(seen) if seen else (None, None)
            out[name] = {
                "broken": sum(m <= 0 for m, _ in seen),
                "smallest": smallest[0],
                "smallest_trial": smallest[1],
            }
        return out

    def _uncertainty(self) -> dict:
        """With --model-uncertainty: which of the model's uncertain parameters moves S most."""
        if not any(r.model for r in self.results):
            return {}
        from verifier.experiments.uncertainty import sensitivity

        return {"model_uncertainty": sensitivity(self.cell, self.results)}


def conditions_of(cell: Cell, vary: list[tuple[str, list]]) -> list[Condition]:
    """Every combination of the varied values, in the order of the grid."""
    if not vary:
        return [Condition({}, cell)]
    keys = [k for k, _ in vary]
    out = []
    for combo in itertools.product(*(values for _, values in vary)):
        changes = dict(zip(keys, combo))
        out.append(Condition(changes, cell_with(cell, changes)))
    return out


def programs_for(conditions: list[Condition], base: Cell, workdir: Path) -> list[str]:
    """Give each condition whose varied keys change the generated program (DS_MAX, the latency
    compensation, I/O numbers ...) its own rebuilt program in `workdir`; the others run the
    built tree as it is. Returns a note per rebuilt condition. A condition that varies nothing
    is the tree's cell: it is not rendered to find that out (templates cost ~0.1 s to load)."""
    from krlgen.generate.render import render_skill

    built = None
    notes = []
    for n, condition in enumerate(conditions):
        if not condition.vary:
            continue
        if built is None:
            built = render_skill(base, "cell.yaml")
        files = render_skill(condition.cell, "cell.yaml")
        if files == built:
            continue
        folder = workdir / f"condition{n}"
        folder.mkdir(parents=True, exist_ok=True)
        for rel, data in files.items():
            (folder / Path(rel).name).write_bytes(data)
        condition.folder = folder
        vary = ", ".join(f"{k}={v}" for k, v in condition.vary.items())
        notes.append(
            f"{vary} changes the generated program: that condition runs a program "
            "krlgen rebuilt for it, not the files of the tree"
        )
    return notes


def crash_text(exc: Exception) -> str:
    """A crashed trial in one line: the exception and where it was raised (file:line)."""
    last = traceback.extract_tb(exc.__traceback__)[-1]
    return f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})"


def run_trial(job: tuple, recorder=None) -> TrialResult:
    """One trial in a worker; a crash of the trial is caught and reported, not raised. The
    faults named in the job get their parameters from the condition's cell; the model's drawn
    parameters (if any) are set in that cell first. A `recorder` (verifier.trial.verify.trial's)
    is attached to the trial."""
    from verifier.trial.faults import faults_for
    from verifier.trial.verify import trial

    cell, folder, condition, k, seed, coverage, fault_names, drawn = job
    try:
        if drawn:
            cell = cell_with(cell, drawn)
        faults = faults_for(cell, fault_names)
        verdict = trial(cell, folder, seed, recorder=recorder, coverage=coverage, faults=faults)
    except Exception as exc:  # noqa: BLE001 - a crashing trial must not end the sweep
        return TrialResult(condition, k, seed, None, crash=crash_text(exc))
    return TrialResult(
        condition,
        k,
        seed,
        verdict.outcome,
        verdict.program_result,
        verdict.agrees,
        verdict.silent_failure,
        verdict.cycle_time_s,
        verdict.grasp_error_mm,
        lines_run=verdict.lines_run,
        model=drawn or None,
        margins={p.name: p.margin for p in verdict.properties},
    )


def sweep(
    conditions: list[Condition],
    folder: Path,
    trials: int,
    seed: int,
    jobs: int,
    progress: bool = False,
    only_trial: int | None = None,
    coverage: bool = False,
    faults: tuple[str, ...] = (),
    model_uncertainty: bool = False,
    cluster=None,
    finished: Iterable[TrialResult] = (),
    arrived: Callable[[TrialResult], None] | None = None,
    recorders: dict | None = None,
) -> list[Condition]:
    """Run `trials` trials of every condition (or just trial `only_trial`) on `jobs` processes,
    or on the workers of `cluster` (a distributed.Client, verifier.experiments.cluster) if given;
    with `coverage` each result carries its lines run (verifier.trial.coverage.merge adds them up).
    Every trial has the `faults` (names, verifier.trial.faults) injected; with
    `model_uncertainty` each draws the model's uncertain parameters (verifier.experiments.
    uncertainty), except those the condition varies.

    The trials of `finished` (results of an earlier run of the same study, from its journal:
    verifier.experiments.journal) are not run again. `arrived` is called here, in this process,
    with each new result as it finishes, in the order they finish. The trials of the conditions
    in `recorders` ({condition: recorder}, with `only_trial`) run in this process with the
    condition's recorder attached (verifier.trial.report's TrialRecorder: the replay of
    `--trial K --report`). Each condition gets its results in the order of its trials, however
    they finished."""
    from verifier.experiments.uncertainty import draw

    done = {(r.condition, r.trial): r for r in finished}
    numbers = [only_trial] if only_trial is not None else list(range(trials))
    work = [
        (
            c.cell,
            c.folder or folder,
            i,
            k,
            trial_seed(seed, i, k),
            coverage,
            tuple(faults),
            draw(c.cell, seed, i, k, fixed=c.vary) if model_uncertainty else {},
        )
        for i, c in enumerate(conditions)
        for k in numbers
        if (i, k) not in done
    ]
    recorders = recorders or {}
    recorded = [job for job in work if job[2] in recorders]
    work = [job for job in work if job[2] not in recorders]
    results: list[TrialResult] = list(done.values())
    total = len(results) + len(recorded) + len(work)
    show = progress and sys.stderr.isatty()

    def arrive(result: TrialResult) -> None:
        results.append(result)
        if arrived is not None:
            arrived(result)
        _progress(show, len(results), total)

    jobs = worker_count(jobs, len(work))
    # SIGTERM ends the sweep like Ctrl-C however its trials run (in this process too: a
    # one-process sweep killed by it left its rebuilt programs' folder behind).
    try:
        with sigterm_raises():
            for job in recorded:
                arrive(run_trial(job, recorders[job[2]]))
            if cluster is not None and work:
                from verifier.experiments.cluster import on_cluster

                on_cluster(work, cluster, arrive)
            elif jobs <= 1:
                for job in work:
                    arrive(run_trial(job))
            else:
                _in_workers(work, jobs, arrive)
    finally:
        if show:  # the progress bar's line ends, also when the sweep is interrupted
            sys.stderr.write("\n")
    for result in sorted(results, key=lambda r: (r.condition, r.trial)):
        conditions[result.condition].results.append(result)
    return conditions


class Terminated(SystemExit):
    """SIGTERM reached the sweep: it ends like Ctrl-C, its workers and temporary folders gone."""


def _terminated(signum, frame) -> None:
    raise Terminated(128 + signum)


@contextmanager
def sigterm_raises() -> Iterator[None]:
    """SIGTERM raises Terminated in the block, so that it ends like Ctrl-C, its workers and
    temporary folders gone (outside the main thread SIGTERM is left as it is)."""
    try:
        previous = signal.signal(signal.SIGTERM, _terminated)
    except ValueError:  # not the main thread
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _in_workers(work: list[tuple], jobs: int, arrived: Callable[[TrialResult], None]) -> None:
    """The trials in `jobs` forked processes, each result handed to `arrived` as it finishes."""
    with Workers(jobs) as workers:
        workers.run(run_trial, work, lambda n, result: arrived(result))


class Workers:
    """`jobs` forked processes that run jobs as `run` hands them out, for as long as the `with`
    block lasts (a falsifier's batches reuse them). Whatever ends the block early (Ctrl-C,
    SIGTERM, which `sweep` turns into Terminated, an error) kills the workers at once rather than
    letting them run the jobs still queued; a worker whose parent dies, even by SIGKILL, is
    killed by the kernel (_worker_start)."""

    def __init__(self, jobs: int):
        import multiprocessing

        self.pool = ProcessPoolExecutor(
            max_workers=jobs,
            mp_context=multiprocessing.get_context("fork"),
            initializer=_worker_start,
            initargs=(os.getpid(),),
        )

    def run(self, function: Callable, work: list, arrived: Callable[[int, object], None]) -> None:
        """`function(job)` of each job of `work`; `arrived(n, result)` with each job's number
        and result as it finishes (as they finish, not in order: a trial done while an earlier
        one still runs is journaled at once, and an interrupt loses only those still running)."""
        futures = {self.pool.submit(function, job): n for n, job in enumerate(work)}
        for future in as_completed(futures):
            arrived(futures[future], future.result())

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.pool.shutdown()
            return
        # The executor has no way to stop running work; its processes are its own (CPython
        # 3.8 to 3.13 keep them in _processes).
        for process in list(getattr(self.pool, "_processes", {}).values()):
            process.kill()
        self.pool.shutdown(wait=False, cancel_futures=True)


def _worker_start(parent: int) -> None:
    """In each worker: Ctrl-C is the parent's to handle (it kills the workers), SIGTERM the
    default, and the worker dies with its parent (Linux's PR_SET_PDEATHSIG)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def worker_count(jobs: int, trials: int) -> int:
    """The processes a sweep starts: what `--jobs` asks for, but no more than there are trials
    to run or cores to run them (issue 14: `--jobs 100 --trials 4` forked 100 workers)."""
    return max(1, min(jobs, trials, os.cpu_count() or 1))


def _progress(show: bool, done: int, total: int) -> None:
    if show:
        width = 30
        filled = round(width * done / total)
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} trials")
        sys.stderr.flush()


def table(conditions: list[Condition], trials: int) -> str:
    """The sweep as a table: one line per condition."""
    # A key with one value for all conditions is said once, below the table.
    common = {}
    if len(conditions) > 1:
        first = conditions[0].vary
        common = {k: v for k, v in first.items() if all(c.vary.get(k) == v for c in conditions)}
    names = [
        ", ".join(f"{k}={v}" for k, v in c.vary.items() if k not in common) or "(the cell as it is)"
        for c in conditions
    ]
    width = max([32, *map(len, names)])
    header = (
        f"{'condition':<{width}} {'S':>14} {'f':>14} {'U':>14} {'silent':>6} "
        f"{'err eta/xi mm':>14} {'cycle s':>7}"
    )
    lines = [header]
    for c, name in zip(conditions, names, strict=True):
        s = c.summary()
        cells = []
        for o in OUTCOMES:
            lo, hi = s["ci95"][o]
            cells.append(f"{s['counts'][o]:>3} [{lo * 100:3.0f}-{hi * 100:3.0f}%]")
        err = s["grasp_error_mm"]
        err_text = (
            f"{err['eta']['mean']:+.1f}/{err['xi']['mean']:+.1f}"
            if err["eta"]["mean"] is not None
            else "-"
        )
        cycle = s["cycle_time_s"]["mean"]
        lines.append(
            f"{name:<{width}} {cells[0]:>14} {cells[1]:>14} {cells[2]:>14} "
            f"{s['silent_failures']:>6} {err_text:>14} "
            f"{(f'{cycle:.2f}' if cycle else '-'):>7}"
        )
        for crash in s["crashed"]:
            lines.append(
                f"  trial {crash['trial']} (seed {crash['seed']}) crashed: {crash['error']}"
            )
        broken = [
            f"{name} in {p['broken']} (smallest {p['smallest']:g}"
            f"{' ' + PROPERTIES[name].unit if PROPERTIES[name].unit else ''}, "
            f"trial {p['smallest_trial']})"
            for name, p in s["properties"].items()
            if p["broken"]
        ]
        if broken:
            lines.append("  safety properties broken: " + "; ".join(broken))
        if "model_uncertainty" in s:
            from verifier.experiments.uncertainty import lines as model_lines

            lines += model_lines(s["model_uncertainty"])
    if common:
        lines.append("every condition: " + ", ".join(f"{k}={v}" for k, v in common.items()))
    lines.append(f"{trials} trials per condition; S/f/U counts with 95 % Wilson intervals")
    ran = any(r.margins for c in conditions for r in c.results)
    if ran and not any(p["broken"] for c in conditions for p in c.summary()["properties"].values()):
        lines.append("safety properties (docs/properties.md): held in every trial")
    return "\n".join(lines)
