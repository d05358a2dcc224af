"""The four defects issue 28's review found in the generated PICK_DLO, as `krlgen falsify` found
them: each counterexample kept as a scenario file (tests/scenarios/), replayed against its test
cell (tests/cells/falsify_*.yaml). Each test holds today's violation, and shows that the
defect's own mechanism breaks it (the same trial without it holds). Issue 29 fixes the skill and
flips them: (b) is flipped."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from support import ROOT
from support.cli import exit_code_of

CELLS = ROOT / "tests" / "cells"
SCENARIOS = ROOT / "tests" / "scenarios"


@pytest.fixture(scope="module")
def trees(tmp_path_factory):
    from support.cli import invoke

    out = {}
    folder = tmp_path_factory.mktemp("counterexamples")
    for case in ("a_rescan_strip", "b_override", "c_feed_max", "d_wide_object"):
        tree = folder / case
        assert invoke("build", CELLS / f"falsify_{case}.yaml", "-o", tree).exit_code == 0
        out[case] = tree
    return out


def replayed(run_cli, tree, scenario) -> tuple[int, dict, dict]:
    result = run_cli("verify", tree, "--scenario", scenario, "--json")
    verdict = json.loads(result.stdout)
    return exit_code_of(result), verdict, {p["name"]: p for p in verdict["properties"]}


def margins_of(tree, scenario) -> dict[str, float]:
    """The properties' margins of `scenario` (a Scenario) against `tree`, run in-process."""
    from verifier.trial.verify import locate, trial

    cell, folder, _ = locate(tree, None)
    verdict = trial(cell, folder, scenario.seed, scenario=scenario)
    return {p.name: p.margin for p in verdict.properties}


def test_a_the_rescan_sweeps_the_open_jaws_into_a_cable_b1_never_saw(trees, run_cli):
    code, verdict, props = replayed(
        run_cli, trees["a_rescan_strip"], SCENARIOS / "a_rescan_strip_no_push.yaml"
    )
    assert code == 1
    assert props["no_push"]["held"] is False
    assert props["no_push"]["why"].startswith("an open jaw pushed the cable")
    # the scan lines after the step along xi (LIN P_TO of SCAN_LIN, or the step's LIN P_LINE)
    assert props["no_push"]["line"].split()[-2:] in (["LIN", "P_TO"], ["LIN", "P_LINE"])
    # B1 saw nothing on any line: the program reports nothing in range
    assert verdict["program_result_name"] == "RES_NOTHING"


def test_b_raising_the_override_during_the_watched_feed_no_longer_runs_the_cable_into_the_palm(
    trees, run_cli
):
    """Issue 29, item 3: the guard is timed at the programmed velocity, not at the override the
    motion started with. Before, this counterexample (T1 at 30 %, raised to 92 % during the
    feed) ran the 17.8 mm cable into the palm (margin -0.151 mm); now the palm stays off."""
    from verifier.trial.scenario import load_scenario

    path = SCENARIOS / "b_override_palm_stop.yaml"
    _, _, props = replayed(run_cli, trees["b_override"], path)
    assert props["palm_stop"]["held"] is True, props["palm_stop"]
    assert props["palm_stop"]["margin"] > 1.0
    scenario = load_scenario(path)
    assert scenario.mode == "T1" and scenario.override <= 30
    assert scenario.override_changes and scenario.override_changes[0][1] > 30


def test_c_at_v_feed_max_the_feeds_stop_lands_past_the_palm(trees, run_cli):
    from verifier.trial.scenario import load_scenario

    path = SCENARIOS / "c_feed_max_palm_stop.yaml"
    code, _, props = replayed(run_cli, trees["c_feed_max"], path)
    assert code == 1
    assert props["palm_stop"]["held"] is False
    scenario = load_scenario(path)
    assert scenario.diameter_mm == 13.0  # cable form A itself, nothing thicker
    assert scenario.v_feed > 0.13  # V_FEED_MAX of the sample cell is 0.14 m/s
    # called at the cell's V_F, the same trial stops short of the palm
    nominal = margins_of(trees["c_feed_max"], replace(scenario, v_feed=0.1))
    assert nominal["palm_stop"] > 0


def test_d_after_a_fast_scan_the_open_jaws_are_fed_into_an_object_wider_than_the_aperture(
    trees, run_cli
):
    from verifier.trial.scenario import load_scenario

    path = SCENARIOS / "d_wide_object_fits_aperture.yaml"
    code, _, props = replayed(run_cli, trees["d_wide_object"], path)
    assert code == 1
    assert props["fits_aperture"]["held"] is False
    assert props["fits_aperture"]["why"].startswith("an open jaw struck the 25 mm object")
    scenario = load_scenario(path)
    assert scenario.diameter_mm > 20 and scenario.v_scan > 0.4
    # scanned at the cell's 0.2 m/s, the size check refuses it and nothing is fed into it
    slow = margins_of(trees["d_wide_object"], replace(scenario, v_scan=0.2))
    assert slow["fits_aperture"] > 0


def test_d_even_a_slow_scan_accepts_a_25_mm_object_hanging_far_off(trees, run_cli):
    """What the search found beyond the review: B1's pulse of a black object shortens with its
    distance, so one 25 mm wide at the far end of the plug's window passes the size check at
    V_S 0.23 m/s, within DS_MAX + DS_LATCH."""
    from verifier.trial.scenario import load_scenario

    path = SCENARIOS / "d_wide_object_slow_scan_fits_aperture.yaml"
    code, _, props = replayed(run_cli, trees["d_wide_object"], path)
    assert code == 1
    assert props["fits_aperture"]["held"] is False
    scenario = load_scenario(path)
    assert scenario.diameter_mm >= 25 and scenario.v_scan < 0.3
    # the same object where the plug hangs nominally is refused
    nominal = margins_of(
        trees["d_wide_object"], replace(scenario, fixture_mm=(150.0, 250.0, 1100.0))
    )
    assert nominal["fits_aperture"] > 0


def test_a_replay_with_report_marks_the_moment_and_the_line_it_broke(trees, run_cli, tmp_path):
    from verifier.trial.report import BROKEN_GID, TrialRecorder, timeline_figure
    from verifier.trial.scenario import load_scenario
    from verifier.trial.verify import locate, trial

    path = SCENARIOS / "d_wide_object_fits_aperture.yaml"
    report = tmp_path / "replay"
    result = run_cli("verify", trees["d_wide_object"], "--scenario", path, "--report", report)
    assert exit_code_of(result) == 1
    assert "fits_aperture" in result.stdout and "BROKEN" in result.stdout
    for name in ("verdict.json", "timeline.png", "replay.gif"):
        assert (report / name).stat().st_size > 0, name
    broken = {
        p["name"]: p for p in json.loads((report / "verdict.json").read_text())["properties"]
    }["fits_aperture"]
    assert broken["line"].startswith("PICK_DLO.src:") and broken["at_s"] > 0
    # the timeline has a mark at that moment on every row
    cell, folder, _ = locate(trees["d_wide_object"], None)
    recorder = TrialRecorder(cell)
    scenario = load_scenario(path)
    verdict = trial(cell, folder, scenario.seed, recorder=recorder, scenario=scenario)
    figure = timeline_figure(verdict, recorder)
    marks = {
        round(line.get_xdata()[0], 6)
        for axes in figure.axes
        for line in axes.get_lines()
        if line.get_gid() == BROKEN_GID
    }
    assert round(broken["at_s"], 6) in marks
