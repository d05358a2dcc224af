"""`krlgen run`: load a program with the files of its folder, drive its inputs, report the run.

A stimulus file is a YAML list of `{at: SECONDS, input: N, value: true|false}` and of the
operator's `{at: SECONDS, operator: stop|start}` (a stop holds the program until the next start,
or to the end) and `{at: SECONDS, override: PERCENT}` (the override keys: $OV_PRO from then on).
The report is the JSON object of docs/commands.md (status, error, time_s, globals, events,
trace) or its human form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from krlgen.model.diagnostics import Finding, InputError
from krlgen.model.yaml_source import line_of, load_yaml
from verifier.controller.kinematics import start_axes
from verifier.controller.krc import HOME, Controller, RunResult
from verifier.krl.program_tree import KRL_SUFFIXES, load_tree


@dataclass(frozen=True)
class Stimulus:
    at_s: float
    input: int
    value: bool


@dataclass(frozen=True)
class OperatorEvent:
    at_s: float
    stop: bool  # True: the operator stops the program; False: starts it again


@dataclass(frozen=True)
class OverrideChange:
    at_s: float
    percent: int  # $OV_PRO from at_s on


def operator_stops(events: list[OperatorEvent]) -> tuple[tuple[float, float], ...]:
    """The (stop, start) pairs of a stimulus file's operator events, in time order; a stop
    without a later start holds to the end of the run."""
    stops, stopped_at = [], None
    for event in sorted(events, key=lambda e: e.at_s):
        if event.stop and stopped_at is None:
            stopped_at = event.at_s
        elif not event.stop and stopped_at is not None:
            stops.append((stopped_at, event.at_s))
            stopped_at = None
    if stopped_at is not None:
        stops.append((stopped_at, float("inf")))
    return tuple(stops)


def load_stimulus(path: Path) -> list[Stimulus | OperatorEvent | OverrideChange]:
    """The input changes, operator events and override changes of a stimulus file; InputError
    with file and line for a bad entry."""
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError([Finding(name, 1, 1, f"cannot be read: {exc}")]) from None
    data, lines = load_yaml(text, name)
    if data is None:
        return []
    if not isinstance(data, list):
        raise InputError(
            [
                Finding(
                    name,
                    1,
                    1,
                    "must be a list of {at, input, value}, {at, operator} or {at, override} "
                    "entries",
                )
            ]
        )
    return [_entry(entry, n, name, lines) for n, entry in enumerate(data)]


def _entry(entry, n: int, name: str, lines) -> Stimulus | OperatorEvent | OverrideChange:
    """Entry `n` of the stimulus file `name`; InputError at its line for a bad one."""

    def bad(key: str | None, message: str) -> NoReturn:
        where = line_of(lines, (n,) if key is None else (n, key))
        raise InputError([Finding(name, *where, message, f"[{n}]" + (f".{key}" if key else ""))])

    keys = set(entry) if isinstance(entry, dict) else None
    if keys not in ({"at", "input", "value"}, {"at", "operator"}, {"at", "override"}):
        bad(
            None,
            "each entry needs exactly the keys at, input, value (or at, operator; or at, override)",
        )
    at = entry["at"]
    if not _is_time(at):
        bad("at", f"must be a finite time in s, 0 or more, got {_short(at)}")
    if "operator" in keys:
        if entry["operator"] not in ("stop", "start"):
            bad("operator", f"must be stop or start, got {entry['operator']!r}")
        return OperatorEvent(float(at), entry["operator"] == "stop")
    if "override" in keys:
        percent = entry["override"]
        if isinstance(percent, bool) or not isinstance(percent, int) or not 0 <= percent <= 100:
            bad("override", f"must be a whole percentage 0..100, got {_short(percent)}")
        return OverrideChange(float(at), percent)
    index, value = entry["input"], entry["value"]
    if isinstance(index, bool) or not isinstance(index, int) or index < 1:
        bad("input", f"must be an input number ($IN[N]), got {index!r}")
    if not isinstance(value, bool):
        bad("value", f"must be true or false, got {value!r}")
    return Stimulus(float(at), index, value)


def _is_time(value) -> bool:
    """A stimulus time: a number, finite, 0 or more (an integer too large for a REAL is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value)) and value >= 0
    except OverflowError:
        return False


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


def parse_argument(text: str):
    """A value for the program's parameters: an INT, a REAL, TRUE or FALSE."""
    upper = text.strip().upper()
    if upper in ("TRUE", "FALSE"):
        return upper == "TRUE"
    try:
        number = int(text)
    except ValueError:
        pass
    else:
        if not -(2**31) <= number < 2**31:
            raise ValueError(f"{text!r} is beyond KRL's INT range (-2147483648..2147483647)")
        return number
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{text!r} is no INT, REAL or BOOL value") from None
    if not math.isfinite(value) or abs(value) > REAL_MAX:
        raise ValueError(f"{text!r} is no REAL value: KRL's REAL is finite, at most {REAL_MAX:g}")
    return value


# The largest KRL REAL (single precision).
REAL_MAX = 3.4028234663852886e38


def run_program(
    program: Path,
    args: tuple = (),
    stimulus: list[Stimulus] = (),
    until_s: float = 60.0,
    trace: bool = False,
    axes: tuple = HOME,
    profile: str = "krc1",
    cell=None,
    operation: dict | None = None,
) -> tuple[Controller, RunResult]:
    """Run the main routine of `program` with the other files of its folder loaded; with a
    cell, from its start pose and with its barriers seeing the ideal cable (verifier.cell.ideal_cell).
    `operation`: the Controller's mode, override, operator_stops and override_changes."""
    from verifier.cell.ideal_cell import IdealCell

    folder = [
        p
        for p in sorted(program.parent.iterdir())
        if p.is_file() and p.suffix.lower() in KRL_SUFFIXES
    ]
    tree = load_tree(folder if program in folder else [*folder, program])
    if tree.syntax_errors:
        raise InputError([Finding(e.file, e.line, e.column, e.message) for e in tree.syntax_errors])
    if cell is not None:
        axes = start_axes(cell)
    operation = dict(operation or {})
    from_file = operator_stops([s for s in stimulus if isinstance(s, OperatorEvent)])
    operation["operator_stops"] = (*operation.get("operator_stops", ()), *from_file)
    keys = tuple((s.at_s, s.percent) for s in stimulus if isinstance(s, OverrideChange))
    operation["override_changes"] = (*operation.get("override_changes", ()), *keys)
    controller = Controller(tree, profile=profile, axes=axes, trace=trace, **operation)
    if cell is not None:
        controller.tick_hooks.append(IdealCell(cell))
    for s in stimulus:
        if isinstance(s, Stimulus):
            controller.set_input(s.input, s.value, s.at_s)
    entry = controller.program.modules.get(program.stem.upper())
    routine = entry.routines.get(program.stem.upper()) if entry is not None else None
    if routine is not None and len(args) > len(routine.params):
        names = ", ".join(p.name for p in routine.params) or "none"
        raise InputError(
            [
                Finding(
                    "--arg",
                    1,
                    1,
                    f"{len(args)} values for {routine.name}, which has "
                    f"{len(routine.params)} parameters ({names})",
                )
            ]
        )
    result = controller.run(program.stem, tuple(args), until_s)
    return controller, result


def report(controller: Controller, result: RunResult, with_trace: bool) -> dict:
    """The JSON object of `krlgen run --json`."""
    error = None
    if result.error is not None:
        error = result.error.as_json()
        if result.error.number:
            error["number"] = result.error.number
    out = {
        "status": result.status,
        "error": error,
        "time_s": result.time_s,
        "globals": controller.data_lists(),
        "modules": controller.data_by_module(),
        "events": result.events,
    }
    if with_trace:
        out["trace"] = result.trace
    return out
