"""The falsifier's search itself (verifier.experiments.falsify), on margins computed from each
trial's scenario by a known formula instead of a simulated trial: what it tries first, that it
is deterministic, that it follows a margin to where it breaks, and how it shrinks. The trials
themselves are tests/verifier/test_falsify.py's and test_counterexamples.py's."""

from __future__ import annotations

import pytest

from krlgen.model.cell import load_cell
from support import SAMPLES
from verifier.experiments.falsify import Falsifier, search
from verifier.experiments.falsify_trials import Margins
from verifier.trial.properties import PROPERTIES

CELL = load_cell(SAMPLES / "cell.yaml")
TARGET_Y = 255.0  # the plug's y (mm) where the made-up no_push breaks, within +/- 0.5 mm


def margins_of(scenario) -> Margins:
    """no_push breaks within 0.5 mm of TARGET_Y (2.5 % of the sample's 20 mm window along y);
    every other property holds with a margin that does not depend on the trial."""
    margins = {name: 5.0 for name in PROPERTIES}
    margins["no_push"] = round(abs(scenario.fixture_mm[1] - TARGET_Y) - 0.5, 3)
    return Margins(margins=margins, cycle_time_s=3.0)


def run(batch):
    return [margins_of(t.scenario) for t in batch]


def searched(strategy="guided", seed=1, budget=300, **options):
    falsifier = Falsifier(CELL, seed, budget, ("no_push",), strategy, **options)
    return falsifier, search(falsifier, run)


def test_the_first_trials_are_the_nominal_cell_and_each_ranges_ends():
    falsifier = Falsifier(CELL, 0, 100, ("no_push",))
    steps = falsifier.steps()
    (nominal,) = next(steps)
    assert nominal.kind == "nominal" and nominal.scenario.fixture_mm == (150.0, 250.0, 1100.0)
    # the operator's actions are there, but do nothing: a change to the override it has
    assert all(p == nominal.scenario.override for _, p in nominal.scenario.override_changes)
    first = steps.send([margins_of(nominal.scenario)])
    edges = [t for t in first if t.kind == "edge"]
    ys = sorted(t.scenario.fixture_mm[1] for t in edges if t.scenario.fixture_mm[1] != 250.0)
    assert ys == [240.0, 260.0]  # fixture_tolerance y is 10 mm
    assert {t.scenario.mode for t in edges} >= {"T1", "AUT"}


def test_the_same_seed_searches_the_same_trials():
    one, first = searched(seed=3)
    other, second = searched(seed=3)
    assert [t.scenario for t in one.tried] == [t.scenario for t in other.tried]
    assert first.findings["no_push"].first_broken == second.findings["no_push"].first_broken
    another, _ = searched(seed=4)
    assert [t.scenario for t in another.tried] != [t.scenario for t in one.tried]


def test_it_breaks_the_margin_it_follows_and_shrinks_the_rest_back_to_the_nominal_cell():
    _, report = searched(seed=1)
    finding = report.findings["no_push"]
    assert finding.broken and report.trials < 300
    scenario = finding.counterexample.scenario
    assert abs(scenario.fixture_mm[1] - TARGET_Y) <= 0.5  # still breaks
    # everything the made-up margin does not depend on is back at the cell's nominal value
    assert scenario.fixture_mm[0] == 150.0 and scenario.fixture_mm[2] == 1100.0
    assert scenario.v_scan == CELL.skill.v_scan and scenario.v_feed == CELL.skill.v_feed
    assert scenario.mode == CELL.operation.mode and scenario.override == CELL.operation.override
    assert scenario.override_changes == () and scenario.stops == ()
    assert scenario.start_offset_mm == (0.0, 0.0, 0.0)
    # the other properties held throughout: no counterexample, their margin the constant
    assert not report.findings["palm_stop"].broken
    assert report.findings["palm_stop"].smallest == 5.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_search_follows_the_margin_into_a_target_uniform_draws_seldom_hit(seed):
    """A target a tenth as wide (0.2 mm of the 20 mm window: 1 %): the search finds it within
    300 trials for these seeds. Its own uniform share (15 % of each batch, after the ~40 trials
    of the ends and the first draws) would need about 700 trials on average: it is CMA-ES
    following the margin that gets there."""

    def narrow(batch):
        out = []
        for t in batch:
            m = margins_of(t.scenario)
            m.margins["no_push"] = round(abs(t.scenario.fixture_mm[1] - TARGET_Y) - 0.1, 3)
            out.append(m)
        return out

    falsifier = Falsifier(CELL, seed, 300, ("no_push",), shrink=False, deepen=0)
    report = search(falsifier, narrow)
    first = report.findings["no_push"].first_broken
    assert first is not None
    assert falsifier.tried[first].kind == "cma:no_push"


def test_a_crashed_trial_counts_as_far_from_breaking_and_is_reported():
    def crashing(batch):
        return [
            Margins(None, crash="RuntimeError: boom (x.py:1)")
            if t.index == 2
            else margins_of(t.scenario)
            for t in batch
        ]

    falsifier = Falsifier(CELL, 1, 30, ("no_push",))
    report = search(falsifier, crashing)
    assert [t.index for t in report.crashed] == [2]
    assert report.crashed[0].result.crash.startswith("RuntimeError: boom")
