"""The journal of a study (`krlgen verify --trials/--vary ... --report DIR`): DIR/trials.jsonl,
every trial's result written the moment it finishes, so that `--resume` runs only the trials an
interrupted study had not finished.

Line 1 is the header: what defines the study (krlgen's version, the seed, the conditions, the
trials, the faults, --model-uncertainty, --coverage, the operator's mode, override and stops,
and digests of the cell, of every condition's program and of the model's code: a study journaled
before a change of the physics or the controller model is not resumed with the changed one).
Each further line is one trial's TrialResult, in the order the trials finished; its condition and trial number say which trial it
is, and its seed is checked against the one the study draws for it. The command's own process
writes the lines as the results arrive, from local processes or a cluster alike, each with one
write to an unbuffered file: Ctrl-C, SIGTERM and even SIGKILL keep every trial finished before.
A last line cut short (the process killed while writing it, a full disk) is dropped on resume
and its trial run again; a journal of another study is refused, never mixed with this one.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Self

from krlgen import __version__
from krlgen.model.diagnostics import KrlgenError
from verifier.experiments.sweep import TrialResult, trial_seed

JOURNAL = "trials.jsonl"  # in the report folder
FORMAT = "krlgen study journal 1"  # the header's "journal": what kind of file this is

# The header's keys that define the study, and how a refusal names each.
DEFINING = {
    "krlgen": "krlgen's version",
    "seed": "--seed",
    "vary": "--vary",
    "trials": "--trials",
    "trial": "--trial",
    "faults": "--fault",
    "model_uncertainty": "--model-uncertainty",
    "coverage": "--coverage",
    "operation": "--mode/--override/--stop",
    "cell": "the cell",
    "programs": "the program",
    "model": "the model",
}


class JournalError(KrlgenError):
    """The journal cannot be used: another study's, damaged, or not writable; `str()` is one
    line, to follow `krlgen verify: `."""


@dataclass(frozen=True)
class Study:
    """What defines a study: two runs agreeing on all of it run the same trials with the same
    results, so a resumed study can take the finished ones from the journal."""

    seed: int
    vary: list  # [[key, [value, ...]], ...] as --vary gave them
    trials: int
    trial: int | None  # --trial K: that trial of each condition alone
    faults: list[str]
    model_uncertainty: bool
    coverage: bool
    operation: dict  # the operation.* keys --mode, --override and --stop set
    cell: str  # digest of the cell as validated (cell_digest)
    programs: str  # digest of each condition's program files (programs_digest)
    krlgen: str = __version__
    model: str = field(default_factory=lambda: model_digest())  # the model's code (model_digest)

    def header(self) -> dict:
        """The journal's first line, as JSON reads it back (lists, not tuples)."""
        return json.loads(json.dumps({"journal": FORMAT, **asdict(self)}, default=str))

    def conditions(self) -> int:
        return math.prod(len(values) for _, values in self.vary)

    def numbers(self) -> list[int]:
        """The trial numbers each condition runs."""
        return [self.trial] if self.trial is not None else list(range(self.trials))


def cell_digest(cell) -> str:
    """A digest of the cell as validated (its file's content, whatever the layout or comments)."""
    return hashlib.sha256(cell.model_dump_json().encode()).hexdigest()


@lru_cache(maxsize=1)
def model_digest() -> str:
    """A digest of the code that decides a trial's result beyond the cell and the program: the
    cell's validation (krlgen.model) and the verifier (parser, controller model, physical cell,
    trials). The version number alone does not change with the model between releases."""
    import krlgen.model
    import verifier

    digest = hashlib.sha256()
    for package in (krlgen.model, verifier):
        root = Path(package.__file__).parent
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root.parent).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return digest.hexdigest()


def programs_digest(folders: list[Path]) -> str:
    """A digest of the KRL files of each condition's program folder, in condition order."""
    from verifier.experiments.cluster import ProgramFiles, program_files

    digest = hashlib.sha256()
    for folder in folders:
        files = program_files(folder)
        digest.update(
            (files.digest if isinstance(files, ProgramFiles) else f"unreadable {folder}").encode()
        )
    return digest.hexdigest()


class Journal:
    """An open journal: `append` writes a trial's result as one line, at once; `held` counts
    the trials it holds, so that an interrupted study says as many are done as it holds
    (wherever the interrupt came: a signal cannot be held back from every thread)."""

    def __init__(self, path: Path, file):
        self.path = path
        self._file = file
        self.held = 0

    def append(self, result: TrialResult) -> None:
        self._write((json.dumps(asdict(result)) + "\n").encode())
        self.held += 1

    def _write(self, data: bytes) -> None:
        try:
            view = memoryview(data)
            while view:  # one write(2) for a regular file; the loop for a short write
                view = view[self._file.write(view) :]
        except OSError as exc:
            raise JournalError(
                f"--report: cannot write {self.path} ({exc.strerror or exc}); the trials "
                "finished before are in it"
            ) from None

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def start(path: Path, study: Study) -> Journal:
    """A new journal of `study` at `path`, replacing any journal there (the study starts over)."""
    return create(path, study.header())


def create(path: Path, header: dict, kind: type[Journal] = Journal) -> Journal:
    """A new journal (of `kind`) at `path` with its header line, replacing any file there."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        file = open(path, "wb", buffering=0)  # noqa: SIM115 - the Journal closes it
    except OSError as exc:
        raise JournalError(f"--report: cannot write {path} ({exc.strerror or exc})") from None
    journal = kind(path, file)
    journal._write((json.dumps(header) + "\n").encode())
    return journal


def reopen(path: Path, data: bytes, partial: bytes, kind: type[Journal] = Journal) -> Journal:
    """The journal at `path` (which held `data`) open to append, its last line dropped when it
    was cut short (`partial`: its trial runs again)."""
    try:
        file = open(path, "r+b", buffering=0)  # noqa: SIM115 - the Journal closes it
        file.truncate(len(data) - len(partial))
        file.seek(0, os.SEEK_END)
    except OSError as exc:
        raise JournalError(f"--report: cannot write {path} ({exc.strerror or exc})") from None
    return kind(path, file)


@dataclass
class Resumed:
    """A journal reopened by `resume`: the results it held, open to append the others."""

    journal: Journal
    finished: list[TrialResult]
    found: bool  # False: there was no journal to resume, a new one was started
    cut_short: bool  # its last line was cut short and dropped


def resume(path: Path, study: Study) -> Resumed:
    """The journal at `path` reopened for `study`: its finished trials, checked to be this
    study's, and the journal open to append the rest. A file that holds not even a whole header
    line is no journal yet: a new one is started. JournalError when it is another study's or
    damaged."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        data = b""
    except OSError as exc:
        raise JournalError(f"--resume: cannot read {path} ({exc.strerror or exc})") from None
    *lines, partial = data.split(b"\n")
    if not lines:
        return Resumed(start(path, study), [], False, False)
    finished = _read(path, lines, study)
    journal = reopen(path, data, partial)
    journal.held = len(finished)
    return Resumed(journal, finished, True, bool(partial))


def _read(path: Path, lines: list[bytes], study: Study) -> list[TrialResult]:
    """The finished trials of the journal's whole lines; JournalError if they are not
    `study`'s."""
    header = _json(lines[0])
    if not isinstance(header, dict) or header.get("journal") != FORMAT:
        raise JournalError(
            f"--resume: {path}:1: not the journal of a krlgen study; run without --resume to "
            "start the study over"
        )
    expected = study.header()
    differences = [
        _difference(key, header.get(key), expected[key])
        for key in DEFINING
        if header.get(key) != expected[key]
    ]
    if differences:
        raise JournalError(
            f"--resume: {path} is the journal of another study: {'; '.join(differences)}; run "
            "without --resume to start the study over"
        )
    conditions, numbers = study.conditions(), set(study.numbers())
    finished: dict[tuple[int, int], int] = {}
    results = []
    for n, line in enumerate(lines[1:], 2):
        result = _result(_json(line))
        if result is None:
            raise JournalError(
                f"--resume: {path}:{n}: not a trial's result: the journal is damaged"
            )
        where = f"--resume: {path}:{n}: trial {result.trial} of condition {result.condition}"
        if result.condition not in range(conditions) or result.trial not in numbers:
            raise JournalError(f"{where} is not one of this study's")
        expected_seed = trial_seed(study.seed, result.condition, result.trial)
        if result.seed != expected_seed:
            raise JournalError(
                f"{where} has the seed {result.seed}, not {expected_seed} as this study draws it"
            )
        first = finished.setdefault((result.condition, result.trial), n)
        if first != n:
            raise JournalError(f"{where} is in it twice (line {first} too)")
        results.append(result)
    return results


def _difference(key: str, there, here) -> str:
    """How the journal's study differs from this one in `key`, in words."""
    if key == "krlgen":
        return f"it was written by krlgen {there}, this is krlgen {here}"
    if key == "cell":
        return "the cell is not the one it ran (its file was changed, or --cell names another)"
    if key == "programs":
        return "the program is not the one it ran (built again or edited since)"
    if key == "model":
        return "krlgen's model of the cell is not the one it ran (its code changed since)"
    return f"{DEFINING[key]}: {_shown(key, there)} there, {_shown(key, here)} here"


def _shown(key: str, value) -> str:
    if isinstance(value, bool):
        return "given" if value else "not given"
    if value in (None, [], {}):
        return "none" if key != "trial" else "not given"
    if key == "vary" and isinstance(value, list):
        try:
            return " ".join(f"{k}={','.join(map(str, values))}" for k, values in value)
        except (TypeError, ValueError):
            return repr(value)
    if key == "faults" and isinstance(value, list):
        return ",".join(map(str, value))
    if key == "operation" and isinstance(value, dict):
        return ", ".join(f"{k}={v}" for k, v in value.items())
    return str(value)


def _json(line: bytes):
    try:
        return json.loads(line)
    except ValueError:  # a line that is no JSON, or not UTF-8
        return None


_FIELDS = {f.name for f in fields(TrialResult)}


def _result(row) -> TrialResult | None:
    """The TrialResult of a journal line's JSON; None when it is not one."""
    if not isinstance(row, dict) or set(row) != _FIELDS:
        return None
    result = TrialResult(**row)
    if not all(isinstance(getattr(result, k), int) for k in ("condition", "trial", "seed")):
        return None
    if isinstance(result.lines_run, dict):  # JSON keys are text: the line numbers again
        try:
            result.lines_run = {
                name: {int(line): n for line, n in counts.items()}
                for name, counts in result.lines_run.items()
            }
        except (AttributeError, TypeError, ValueError):
            return None
    return result
