"""Running every fault (`krlgen verify --faults all`) and judging each: did the program handle
the fault as the skill's error handling must (verifier.trial.faults says what each fault breaks
and which results it demands)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from krlgen.model.cell import FAULT_NAMES, Cell
from verifier.trial.faults import Fault, StuckValve, faults_for
from verifier.trial.properties import broken_names
from verifier.trial.verdict import Verdict


def judge(faults: tuple[Fault, ...], verdict: Verdict, cell: Cell) -> tuple[bool, str]:
    """Whether the program handled `faults` with a result they demand, and why (or why not)."""
    result = verdict.program_result_name
    if verdict.error is not None:
        return False, f"the program stopped with an error: {verdict.error['message']}"
    if verdict.silent_failure:
        why = "SILENT FAILURE: RES_OK, but the cable is not held"
        if any(isinstance(f, StuckValve) for f in faults) and cell.io.gripper_closed_in is None:
            why += " (the cell has no io.gripper_closed_in to see the jaws)"
        return False, why
    if not verdict.agrees:
        return False, f"{result} disagrees with the cell ({verdict.outcome})"
    expected = {r: why for f in faults for r, why in f.expected.items()}
    if expected and result not in expected:
        return False, f"{result}, but the skill's error handling demands {' or '.join(expected)}"
    moved = [e["t"] for e in verdict.events if e["kind"] == "motion_start"]
    if moved and any(f.robot_stays for f in faults):
        return False, f"{result}, but the robot moved (at {moved[0]:.3f} s): it must stay"
    if expected:
        return True, expected[result]
    if verdict.outcome == "U":
        return True, f"not picked, and {result} says so"
    return True, f"survived: picked ({verdict.outcome}), and {result} says so"


@dataclass
class FaultTrial:
    """One trial with `fault` injected: its verdict (None when the trial crashed) and the judgement."""

    fault: str
    verdict: Verdict | None
    expected: tuple[str, ...]  # the results the fault demands; empty: any the cell agrees with
    handled: bool
    why: str

    def as_json(self) -> dict:
        v = self.verdict
        return {
            "fault": self.fault,
            "expected": list(self.expected),
            "program_result": v.program_result if v else None,
            "program_result_name": v.program_result_name if v else None,
            "outcome": v.outcome if v else None,
            "handled": self.handled,
            "why": self.why,
            "silent_failure": v.silent_failure if v else False,
            "error": v.error if v else None,
            "cycle_time_s": v.cycle_time_s if v else None,
            "seed": v.seed if v else None,
            "properties": [p.as_json() for p in v.properties] if v else None,
        }

    @property
    def broken(self) -> list[str]:
        """The safety properties the trial broke (docs/properties.md)."""
        return broken_names(self.verdict.properties) if self.verdict else []


def run_every_fault(
    cell: Cell, folder: Path, seed: int, cluster=None, **trial_options
) -> list[FaultTrial]:
    """One trial per fault with the seed `seed`, each fault alone; `trial_options` go to
    `verify.trial` (e.g. coverage), and each FaultTrial keeps its Verdict. With `cluster` (a
    distributed.Client) the trials run on its workers (verifier.experiments.cluster)."""
    if cluster is not None:
        from verifier.experiments.cluster import faults_on_cluster

        return faults_on_cluster(cell, folder, seed, FAULT_NAMES, cluster, **trial_options)
    return [fault_trial(cell, folder, seed, name, **trial_options) for name in FAULT_NAMES]


def fault_trial(cell: Cell, folder: Path, seed: int, name: str, **trial_options) -> FaultTrial:
    """The trial with the fault `name` alone, judged; a crash of the trial is its judgement."""
    from verifier.trial.verify import trial

    faults = faults_for(cell, (name,))
    try:
        verdict = trial(cell, folder, seed, faults=faults, **trial_options)
    except Exception as exc:  # noqa: BLE001 - one crashing trial must not end the others
        from verifier.experiments.sweep import crash_text

        why = f"the trial crashed: {crash_text(exc)}"
        return FaultTrial(name, None, tuple(faults[0].expected), False, why)
    handled, why = judge(faults, verdict, cell)
    return FaultTrial(name, verdict, tuple(faults[0].expected), handled, why)


def fault_table(trials: list[FaultTrial]) -> str:
    """The trials of `run_every_fault` as a table, one line per fault."""
    w = max([18, *(len(t.fault) for t in trials)])
    lines = [f"{'fault':<{w}} {'program result':<18} {'outcome':<7} {'handled':<7} why"]
    for t in trials:
        v = t.verdict
        result = v.program_result_name if v else "-"
        outcome = v.outcome if v else "-"
        lines.append(
            f"{t.fault:<{w}} {result:<18} {outcome:<7} {'yes' if t.handled else 'NO':<7} {t.why}"
        )
        if t.broken:
            lines.append(f"{'':<{w}}   safety properties broken: {', '.join(t.broken)}")
    handled = sum(t.handled for t in trials)
    lines.append(f"{handled} of {len(trials)} faults handled as the skill's error handling demands")
    broke = [t.fault for t in trials if t.broken]
    if broke:
        lines.append(f"{len(broke)} broke a safety property: {', '.join(broke)}")
    return "\n".join(lines)
