"""KRL line coverage, in the manner of gcov: which lines of the verified .src files ran.

An executable line is one on which a statement of a routine's statement section starts (the
AST's `Statement` nodes, also inside IF, SWITCH and the loops, in functions and interrupt
handlers). An IF, SWITCH, FOR, WHILE, REPEAT or LOOP counts on its first line, each time the
advance run reaches it; the lines of its body count once per pass. Not executable: DEF, DEFFCT,
END, ENDFCT, declarations (DECL, INT ..., SIGNAL, EXT), ELSE, CASE, DEFAULT and the END... lines
of blocks, UNTIL, labels (a GOTO jumps past them), comments, folds, blank lines, `&` headers and
data lists. A TRIGGER line counts when the advance run passes it, not again when its action runs.

A controller made with `coverage=True` counts the executed statements by (file, line)
(`Controller.lines_run`); `lines_by_file` keys them by file name, `{"PICK_DLO.src": {34: 1}}`,
the form a Verdict and a sweep's TrialResult carry, and `merge` adds such maps over trials and
faults. Keying by file name assumes the files of one program folder, as `krlgen verify` runs.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from verifier.krl import ast
from verifier.krl.parser import decode_source, normalise_source
from verifier.krl.program_tree import ProgramTree

LineMap = dict[str, dict[int, int]]  # file name -> {line: times run}

NOT_RUN = "#####"
NOT_EXECUTABLE = "-"


def executable_lines(tree: ProgramTree) -> dict[str, set[int]]:
    """The executable lines of every code file (.src, .sub) of `tree`, by file name."""
    out: dict[str, set[int]] = {}
    for module in tree.modules:
        if module.code is None:
            continue
        lines = out.setdefault(Path(module.code.file).name, set())
        for routine in module.code.routines:
            lines.update(_statement_lines(routine.body))
    return out


def _statement_lines(body: tuple[ast.Statement, ...]) -> Iterator[int]:
    for stmt in body:
        if not isinstance(stmt, ast.Label):
            yield stmt.line
        for block in _blocks(stmt):
            yield from _statement_lines(block)


def _blocks(stmt: ast.Statement) -> Iterator[tuple[ast.Statement, ...]]:
    if isinstance(stmt, ast.If):
        yield stmt.body
        if stmt.orelse:
            yield stmt.orelse
    elif isinstance(stmt, ast.Switch):
        for case in stmt.cases:
            yield case.body
        if stmt.default:
            yield stmt.default
    elif isinstance(stmt, (ast.For, ast.While, ast.Repeat, ast.Loop)):
        yield stmt.body


def lines_by_file(counts: Mapping[tuple[str, int], int]) -> LineMap:
    """A controller's `lines_run` ({(file, line): n}) keyed by file name, lines sorted."""
    out: LineMap = {}
    for (file, line), n in sorted(counts.items()):
        file_lines = out.setdefault(Path(file).name, {})
        file_lines[line] = file_lines.get(line, 0) + n
    return out


def _lines_of(run) -> Mapping | None:
    if run is None or isinstance(run, Mapping):
        return run
    if hasattr(run, "verdict"):  # verifier.trial.faults' FaultTrial; its verdict is None on a crash
        return _lines_of(run.verdict)
    return run.lines_run


def merge(runs: Iterable) -> LineMap:
    """The lines run over several runs, counts added: each item a Verdict or a sweep's
    TrialResult (its `lines_run`), a FaultTrial of `--faults all` (its verdict's), a line map
    ({file name: {line: n}}, or {file name: [line, ...]} for once each), or None; a run without
    lines (no coverage, a crashed trial) adds nothing."""
    out: LineMap = {}
    for run in runs:
        for name, counts in (_lines_of(run) or {}).items():
            merged = out.setdefault(name, {})
            pairs = counts.items() if isinstance(counts, Mapping) else ((n, 1) for n in counts)
            for line, n in pairs:
                merged[int(line)] = merged.get(int(line), 0) + n
    return {name: dict(sorted(counts.items())) for name, counts in sorted(out.items())}


def runs_counted(runs: Iterable) -> int:
    """How many of `runs` (as for `merge`) carry lines run."""
    return sum(_lines_of(run) is not None for run in runs)


def same_program(folder: Path, other: Path) -> bool:
    """Whether two program folders hold the same code files, byte for byte (a sweep's rebuilt
    program may differ from the tree's in its lines, and then its coverage is not the tree's)."""

    def code(f: Path) -> dict[str, bytes]:
        return {
            p.name.upper(): p.read_bytes()
            for p in f.iterdir()
            if p.is_file() and p.suffix.lower() in (".src", ".sub")
        }

    return code(folder) == code(other)


@dataclass(frozen=True)
class FileCoverage:
    """One code file: its text, its executable lines and how often each line ran."""

    name: str
    path: str  # as the tree names it, for `path:line:` messages
    source: tuple[str, ...]  # the file's lines, line 1 first
    executable: frozenset[int]
    counts: dict[int, int]

    @property
    def run(self) -> list[int]:
        """The executable lines that ran at least once."""
        return sorted(n for n in self.executable if self.counts.get(n, 0) > 0)

    @property
    def not_run(self) -> list[int]:
        """The executable lines that never ran."""
        return sorted(n for n in self.executable if self.counts.get(n, 0) == 0)

    @property
    def percent(self) -> float | None:
        """Executable lines run, in percent; None for a file without executable lines."""
        return 100.0 * len(self.run) / len(self.executable) if self.executable else None


def coverage_of(tree: ProgramTree, lines_run: LineMap) -> list[FileCoverage]:
    """The coverage of each code file of `tree` from merged `lines_run`, in the tree's order."""
    executable = executable_lines(tree)
    files = []
    for module in tree.modules:
        if module.code is None:
            continue
        path = module.code.file
        name = Path(path).name
        text = normalise_source(decode_source(Path(path).read_bytes()))
        files.append(
            FileCoverage(
                name=name,
                path=path,
                source=tuple(text.split("\n")[:-1]),
                executable=frozenset(executable[name]),
                counts=dict(lines_run.get(name, {})),
            )
        )
    return files


def _percent_text(run: int, total: int) -> str:
    if total == 0:
        return "no executable lines"
    return f"{run}/{total} lines run ({100.0 * run / total:.1f} %)"


def summary(files: list[FileCoverage], runs: int) -> list[str]:
    """The coverage in words: the total over `runs` runs, each file, then each line never run
    as `path:line: not run: text`."""
    run = sum(len(f.run) for f in files)
    total = sum(len(f.executable) for f in files)
    out = [f"coverage over {runs} run{'s' * (runs != 1)}: {_percent_text(run, total)}"]
    out += [f"  {f.name}: {_percent_text(len(f.run), len(f.executable))}" for f in files]
    for f in files:
        out += [f"{f.path}:{n}: not run: {f.source[n - 1].strip()}" for n in f.not_run]
    return out


def listing(file: FileCoverage, runs: int) -> str:
    """The file annotated like gcov's: each line prefixed by its run count, `#####` for an
    executable line that never ran, `-` for a line that is not executable."""
    out = [
        f"{NOT_EXECUTABLE:>9}:{0:>5}:Source:{file.name}",
        f"{NOT_EXECUTABLE:>9}:{0:>5}:Runs:{runs}",
        f"{NOT_EXECUTABLE:>9}:{0:>5}:Lines:{_percent_text(len(file.run), len(file.executable))}",
    ]
    for n, text in enumerate(file.source, 1):
        if n not in file.executable:
            mark = NOT_EXECUTABLE
        else:
            mark = str(file.counts.get(n, 0)) if file.counts.get(n, 0) else NOT_RUN
        out.append(f"{mark:>9}:{n:>5}:{text}")
    return "\n".join(out) + "\n"


def write_listings(folder: Path, files: list[FileCoverage], runs: int) -> list[Path]:
    """The annotated listing of each file as `folder/coverage/<name>.txt`; the files written."""
    out = folder / "coverage"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for f in files:
        path = out / f"{f.name}.txt"
        path.write_text(listing(f, runs), encoding="utf-8")
        written.append(path)
    return written


def as_json(files: list[FileCoverage], runs: int) -> dict:
    """The coverage as a JSON object: totals, and per file its counts and the lines not run."""
    run = sum(len(f.run) for f in files)
    total = sum(len(f.executable) for f in files)
    return {
        "runs": runs,
        "lines": total,
        "run": run,
        "percent": round(100.0 * run / total, 2) if total else None,
        "files": {
            f.name: {
                "path": f.path,
                "lines": len(f.executable),
                "run": len(f.run),
                "percent": round(f.percent, 2) if f.percent is not None else None,
                "not_run": f.not_run,
                "counts": {str(n): f.counts[n] for n in sorted(f.counts) if n in f.executable},
            }
            for f in files
        },
    }
