"""The mechanisms the paper states about the real cell, as seeded sweeps of the physical cell.

Each test asserts the direction of one mechanism, not a table of outcomes: a verdict of
`krlgen verify` is a prediction of the real cell, and these are the claims about that cell the
paper makes from its experiments (docs/sources.md). The conditions compared run as separate
one-condition sweeps with the same seed, so that they meet the same cables (trial K of
condition 0 draws the same fixture, bend and pulse phases): what differs is only the mechanism.
16 seeded trials per condition: enough to show a direction, small enough for CI. How B1's
physics gives each direction is tested without trials in test_reflex_optics.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

TRIALS = "16"
SEED = "3"
FIRST_SCANS = 64


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from support.cli import built_sample

    return built_sample(tmp_path_factory.mktemp("mechanisms"))


# The paper's skill: its mechanisms are what the paper saw of its own method. krlgen's skill
# scans a line the fast scan saw empty again, slowly, before stepping closer, which turns a
# miss on black tape into a slow, precise measurement (test_fast_scans_miss_black_tape_more).
PAPERS_SKILL = "skill.recheck_empty_scan=false"


def sweep(built, *vary: str) -> dict:
    """The one condition of a seeded sweep of the paper's skill with `vary` (each KEY=VALUE)."""
    from support.cli import invoke

    args = ["verify", built, "--trials", TRIALS, "--seed", SEED, "--jobs", "2", "--json"]
    for v in (*vary, PAPERS_SKILL):
        args += ["--vary", v]
    result = invoke(*args)
    (condition,) = json.loads(result.stdout)["conditions"]
    assert condition["silent_failures"] == 0 and not condition["crashed"], result.output
    # exit 1 only for what the table says: a safety property broken in some trial
    broke = any(p["broken"] for p in condition["properties"].values())
    assert result.exit_code == (1 if broke else 0), result.output
    return condition


def failures(condition: dict) -> int:
    return condition["counts"]["f"] + condition["counts"]["U"]


def eta_error(condition: dict) -> float:
    """How far off the grasps are along the scan, on average, whichever way each scanned."""
    return condition["grasp_error_mm"]["eta"]["mean_abs"]


@pytest.mark.slow
def test_on_black_tape_successes_do_not_rise_with_the_scan_velocity(built):
    slow, fast = (sweep(built, f"skill.v_scan={v}") for v in (0.2, 0.6))
    assert slow["counts"]["S"] >= fast["counts"]["S"]
    assert eta_error(slow) < eta_error(fast)  # the latency's error grows with v_S


@pytest.mark.slow
@pytest.mark.parametrize("v_scan", [0.6, 0.8])
def test_a_brighter_surface_gives_no_more_failures_at_high_speed_than_black_tape(built, v_scan):
    black, white = (
        sweep(built, f"cable.surface={surface}", f"skill.v_scan={v_scan}")
        for surface in ("black_tape", "white_pvc")
    )
    assert failures(white) <= failures(black)
    assert failures(black) > 0  # the speed is high enough to tell them apart


@pytest.mark.slow
def test_a_brighter_surface_gives_a_smaller_eta_error_at_high_speed(built):
    # At 0.2 m/s the difference is a few tenths of a millimetre (test_reflex_optics), less
    # than 16 trials resolve; at 0.6 m/s the late pulses on black tape cost more.
    black, white = (
        sweep(built, f"cable.surface={surface}", "skill.v_scan=0.6")
        for surface in ("black_tape", "white_pvc")
    )
    assert eta_error(white) < eta_error(black)


@pytest.mark.slow
def test_the_middle_of_b1s_range_does_better_than_its_far_limit(built):
    # d = 0.06 m (the middle of B1's 15..100 mm) and d = 0.1 m (its far limit), at 0.4 m/s.
    # At the far limit the cable's light is about at the threshold: the first scan often sees
    # nothing, the skill moves closer and scans again (error 1), which costs time.
    middle, far = (
        sweep(built, f"skill.start.x={x}", "skill.v_scan=0.4") for x in ("100 mm", "60 mm")
    )
    assert middle["counts"]["S"] >= far["counts"]["S"]
    assert middle["cycle_time_s"]["mean"] < far["cycle_time_s"]["mean"] - 0.5


def b1_passes(krc: Path, seeds: range) -> list[int]:
    """Per seeded trial of the tree `krc`: how often B1's input rose within the first scan's
    pass over the cable (within 0.3 s of the first rise)."""
    from verifier.trial.verify import locate, trial

    cell, folder, _ = locate(krc, None)
    rises = []
    for seed in seeds:
        verdict = trial(cell, folder, seed, until_s=3.0)
        times = [
            e["t"]
            for e in verdict.events
            if e["kind"] == "input" and e["index"] == cell.io.b1_in and e["value"]
        ]
        rises.append(sum(1 for t in times if times and t - times[0] < 0.3))
    return rises


@pytest.mark.slow
def test_a_laser_spot_can_slip_between_the_wires_of_a_bundle_an_infrared_spot_sees(tmp_path):
    # Cable form C, a bundle of six wires with gaps: the infrared spot covers several wires and
    # B1 sees one object; a laser's spot under 1 mm falls into a gap at some turns of the bundle,
    # and B1 switches off and on again inside it.
    from support.cli import built_sample

    built = {name: built_sample(tmp_path / name, name) for name in ("cable_c", "cable_c_laser")}
    seeds = range(1, 13)
    infrared, laser = b1_passes(built["cable_c"], seeds), b1_passes(built["cable_c_laser"], seeds)
    assert all(n == 1 for n in infrared)
    assert any(n > 1 for n in laser)


@pytest.mark.slow
def test_fast_scans_miss_black_tape_more_often_than_white_with_krlgens_skill(built):
    # B1's responsiveness on the surface (the paper: white best, black worst), as the default
    # skill meets it at 0.8 m/s: the first scan sees nothing more often on black tape. B1 itself
    # switches on both, but black tape's pulse (about 8.5 mm, 11 ms at 0.8 m/s) is shorter than
    # the KR C1's 12 ms cycle, and a pulse that begins and ends between two cycles never reaches
    # an interrupt; white PVC's (about 11.4 mm, 14 ms) always does. The slow pass over the
    # empty line then finds the cable, so the outcomes need not show it. A miss is a few trials
    # in a hundred (5 of 64 on black tape, none on white): 16 trials would show it only by
    # chance, so the first scans alone (1.5 s of a trial) run 64 times.
    from verifier.experiments.sweep import cell_with, trial_seed
    from verifier.trial.verify import locate, trial

    cell, folder, _ = locate(built, None)
    misses = {}
    for surface in ("black_tape", "white_pvc"):
        varied = cell_with(cell, {"cable.surface": surface, "skill.v_scan": 0.8})
        missed = 0
        for k in range(FIRST_SCANS):
            verdict = trial(varied, folder, trial_seed(int(SEED), 0, k), until_s=1.5)
            # The first scan is the first motion; it ends without B1's begin interrupt when
            # the program never saw the cable in it.
            scan_end = next(
                (e["t"] for e in verdict.events if e["kind"] == "motion_end"), verdict.cycle_time_s
            )
            missed += not any(
                e["kind"] == "interrupt" and e["number"] == varied.skill.interrupts.b1_begin
                for e in verdict.events
                if e["t"] < scan_end
            )
        misses[surface] = missed
    assert misses["black_tape"] > misses["white_pvc"], misses
