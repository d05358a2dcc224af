"""The model's own uncertainty (`krlgen verify --model-uncertainty`): the physical cell's
parameters that no data sheet gives are drawn per trial from their plausible ranges (the cell
file's simulation.uncertainty), and a sweep's summary says how much each moves the rates.

The draws come from their own seeded stream per trial, so the cable, the fixture and the
barriers' pulses and noise of a trial are the same with and without them. What a sweep cannot tell apart
is written down: with N trials per condition, a parameter's effect is the S rate among the
trials drawn in the upper third of its range minus that among the lower third, each third with
its own Wilson interval; an effect inside both intervals is not shown to be one.
"""

from __future__ import annotations

import numpy as np

from krlgen.model.cell import Cell

STREAM = 7  # the last entry of a trial's seed sequence for its parameter draws


def draw(cell: Cell, sweep_seed: int, condition: int, trial: int, fixed=()) -> dict[str, float]:
    """The uncertain parameters of one trial, as `simulation.KEY: value`; keys in `fixed` (the
    condition's varied keys) keep the condition's value."""
    rng = np.random.default_rng(np.random.SeedSequence([sweep_seed, condition, trial, STREAM]))
    drawn = {}
    for key, (low, high) in sorted(cell.simulation.uncertainty.items()):
        value = float(rng.uniform(low, high))  # drawn always, so each key keeps its stream
        if f"simulation.{key}" in fixed or _other_surface(key, cell):
            continue
        drawn[f"simulation.{key}"] = value
    return drawn


def _other_surface(key: str, cell: Cell) -> bool:
    """A remission of a surface the cell's cable does not have: it cannot move anything. Black
    tape's always can: with E1's calibration (b1.gain_black_tape) it sets B1's gain."""
    own = (f"b1.remission_{cell.cable.surface}", "b1.remission_black_tape")
    return key.startswith("b1.remission_") and key not in own


def sensitivity(cell: Cell, results: list) -> dict:
    """Per drawn parameter: its range, the S rate among the trials in the lower and upper third
    of the range (with Wilson intervals) and the difference; the parameters ordered by how much
    they move S, the largest first."""
    from verifier.experiments.sweep import wilson

    done = [r for r in results if r.outcome is not None and r.model]
    table = []
    for key, (low, high) in cell.simulation.uncertainty.items():
        name = f"simulation.{key}"
        values = [(r.model[name], r.outcome == "S") for r in done if name in r.model]
        if not values:
            continue
        third = (high - low) / 3
        ends = {}
        for end, picked in (
            ("low", [s for v, s in values if v <= low + third]),
            ("high", [s for v, s in values if v >= high - third]),
        ):
            n, k = len(picked), sum(picked)
            ends[end] = {"trials": n, "S": k / n if n else None, "ci95": list(wilson(k, n))}
        effect = None
        if ends["low"]["S"] is not None and ends["high"]["S"] is not None:
            effect = ends["high"]["S"] - ends["low"]["S"]
        table.append({"key": name, "range": [low, high], **ends, "effect": effect})
    table.sort(key=lambda row: -abs(row["effect"] or 0.0))
    return {"trials": len(done), "parameters": table}


def lines(summary: dict, most: int = 3) -> list[str]:
    """The few parameters that move S most, one line each, for the sweep's table."""
    out = []
    for row in summary["parameters"][:most]:
        low, high = row["low"], row["high"]
        if low["S"] is None or high["S"] is None:
            continue
        out.append(
            f"  model: {row['key']} {row['range'][0]:g}..{row['range'][1]:g}: S {low['S']:.0%} "
            f"in its lower third ({low['trials']} trials), {high['S']:.0%} in its upper third "
            f"({high['trials']})"
        )
    return out
