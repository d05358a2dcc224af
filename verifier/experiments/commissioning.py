"""`krlgen verify --commissioning`: the built tree as it is brought into service.

A programmer runs a new program first in T1 at a low override, then in T1 at 100 %, then in AUT,
and stops it on the way, by the STOP key or by letting go of the enabling switch. Each stage here
is one seeded trial of the physical cell in that mode and override, with one operator stop at a
seeded random moment of the run (drawn within the cycle the same stage takes without the stop),
lasting STOP_S. A stage passes when the cable is picked, the program says so and every safety
property held (docs/properties.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from krlgen.model.cell import Cell
from verifier.trial.properties import broken_names

# (mode, override %): the order a program is brought into service in.
STAGES = (("T1", 10), ("T1", 100), ("AUT", 100))
STOP_S = 1.0  # how long the operator holds the program
STREAM = 7  # the seed stream of the stops' moments


@dataclass
class Stage:
    mode: str
    override: int
    stop_at_s: float
    verdict: object  # verifier.trial.verdict.Verdict

    @property
    def passed(self) -> bool:
        return self.verdict.outcome == "S" and self.verdict.agrees and not self.broken

    @property
    def broken(self) -> list[str]:
        """The safety properties the stage broke (docs/properties.md)."""
        return broken_names(self.verdict.properties)

    def as_json(self) -> dict:
        return {
            "mode": self.mode,
            "override": self.override,
            "stop_at_s": round(self.stop_at_s, 3),
            "stop_s": STOP_S,
            "passed": self.passed,
            "verdict": self.verdict.as_json(),
        }


def commissioning(cell: Cell, folder: Path, seed: int) -> list[Stage]:
    """The stages of STAGES, each a trial with `seed` and an operator stop."""
    from verifier.experiments.sweep import cell_with
    from verifier.trial.verify import trial

    stages = []
    for n, (mode, override) in enumerate(STAGES):
        plain = cell_with(cell, {"operation.mode": mode, "operation.override": override})
        without = trial(plain, folder, seed)
        rng = np.random.default_rng(np.random.SeedSequence([seed, n, STREAM]))
        stop_at = float(rng.uniform(0.0, max(without.cycle_time_s, 0.1)))
        stopped = cell_with(plain, {"operation.stops": [{"at": stop_at, "duration": STOP_S}]})
        stages.append(Stage(mode, override, stop_at, trial(stopped, folder, seed)))
    return stages


def table(stages: list[Stage]) -> list[str]:
    """One line per stage, as `krlgen verify --commissioning` prints them."""
    lines = [f"{'stage':<14}{'stop at':>9}  {'outcome':<8}{'program':<18}{'cycle':>9}  passed"]
    for s in stages:
        v = s.verdict
        silent = " SILENT FAILURE" if v.silent_failure else ""
        lines.append(
            f"{s.mode + ' at ' + str(s.override) + ' %':<14}{s.stop_at_s:>7.2f} s  "
            f"{v.outcome:<8}{v.program_result_name:<18}{v.cycle_time_s:>7.2f} s  "
            f"{'yes' if s.passed else 'NO'}{silent}"
        )
        if s.broken:
            lines.append(f"  safety properties broken: {', '.join(s.broken)}")
    passed = sum(s.passed for s in stages)
    lines.append(
        f"commissioning: {passed} of {len(stages)} stages passed "
        f"(each with an operator stop of {STOP_S:g} s)"
    )
    return lines
