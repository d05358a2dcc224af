"""Benchmark: is the guided search worth it? (issue 28, item 5)

For each of the four defects the review found, its test cell (tests/cells/falsify_*.yaml) and the
property it breaks, the trials `krlgen falsify` needs to its first counterexample with the guided
search (CMA-ES on the margins) and with uniform random sampling of the same envelope, the same
budget, five seeds each. Goals: the guided search needs at most a fifth of the trials uniform
sampling needs, and finds each defect in 5 of 5 seeds within 500 trials.

Run by hand: `.venv/bin/python bench/falsify.py [--budget 500] [--seeds 5] [--jobs 2]
[--case a ...] [--strategy guided ...]`. Trials are counted from the first (the nominal cell, trial
1); a search that finds nothing within the budget counts as the budget, and the medians say so
with ">". Each search stops at its batch's end once the property broke, without shrinking. With
the whole budget spent by uniform sampling on a rare defect it takes hours on 2 cores: `--case`
and `--strategy` run a part.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

CASES = {
    "a": ("falsify_a_rescan_strip", "no_push", "the rescan step sweeps the jaws into the cable"),
    "b": ("falsify_b_override", "palm_stop", "the override raised during the watched feed"),
    "c": ("falsify_c_feed_max", "palm_stop", "the feed's stop past the palm at V_FEED_MAX"),
    "d": ("falsify_d_wide_object", "fits_aperture", "a wide object fed into after a fast scan"),
}


def first_counterexample(
    cell, folder, prop, seed, budget, strategy, jobs
) -> tuple[int | None, float]:
    """(trials to the first break of `prop`, None if none in the budget; wall seconds)."""
    from verifier.experiments.falsify import Falsifier, search
    from verifier.experiments.falsify_trials import Runner

    falsifier = Falsifier(cell, seed, budget, (prop,), strategy, shrink=False, deepen=0)
    start = time.perf_counter()
    with Runner(cell, folder, jobs) as runner:
        report = search(falsifier, runner.run)
    first = report.findings[prop].first_broken
    return (None if first is None else first + 1), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=500)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--case", action="append", choices=sorted(CASES))
    parser.add_argument("--strategy", action="append", choices=["guided", "uniform"])
    args = parser.parse_args()
    from krlgen.cli import main as krlgen
    from verifier.trial.verify import locate

    rows = []
    with tempfile.TemporaryDirectory() as temporary:
        for key in args.case or sorted(CASES):
            name, prop, what = CASES[key]
            tree = Path(temporary) / name
            try:
                with contextlib.redirect_stdout(io.StringIO()):
                    krlgen(
                        ["build", str(ROOT / "tests" / "cells" / f"{name}.yaml"), "-o", str(tree)]
                    )
            except SystemExit as exit:
                if exit.code:
                    raise
            cell, folder, _ = locate(tree, None)
            found = {}
            for strategy in args.strategy or ["guided", "uniform"]:
                counts = []
                for seed in range(1, args.seeds + 1):
                    trials, wall = first_counterexample(
                        cell, folder, prop, seed, args.budget, strategy, args.jobs
                    )
                    counts.append(trials)
                    shown = "none" if trials is None else str(trials)
                    print(
                        f"({key}) {strategy:7} seed {seed}: {shown:>4} trials, {wall:6.1f} s",
                        flush=True,
                    )
                found[strategy] = counts
            rows.append((key, prop, what, found))
    print()
    print(f"trials to the first counterexample (budget {args.budget}, seeds 1..{args.seeds}):")
    for key, prop, what, found in rows:
        parts = []
        medians = {}
        for strategy, counts in found.items():
            hits = [c for c in counts if c is not None]
            median = statistics.median(c if c is not None else args.budget for c in counts)
            more = ">" if len(hits) * 2 <= len(counts) else ""
            medians[strategy] = median
            listed = ",".join("-" if c is None else str(c) for c in counts)
            parts.append(
                f"{strategy} {len(hits)}/{len(counts)} found, median {more}{median:g} [{listed}]"
            )
        ratio = ""
        if "guided" in medians and "uniform" in medians and medians["uniform"]:
            ratio = f"; guided/uniform {medians['guided'] / medians['uniform']:.2f} (goal <= 0.20)"
        print(f"({key}) {prop}, {what}: " + "; ".join(parts) + ratio)


if __name__ == "__main__":
    main()
