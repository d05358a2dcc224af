"""The mechanisms the paper states about the real cell, as seeded sweeps of the physical cell.

Each test asserts the direction of one mechanism, not a table of outcomes: a verdict of
`krlgen verify` is a prediction of the real cell, and these are the claims about that cell the
paper makes from its experiments (the method's own description, restated in docs/sources.md).
Where today's model predicts the opposite, the test is a strict xfail naming the cause found so
far: it documents the disagreement (issue 12: B1 from its physics), and it fails as XPASS the day
the model gets the mechanism right, so that the marker must go then. 16 seeded trials per
condition: enough to show a direction, small enough for CI.
"""

from __future__ import annotations

import json

import pytest

from support import SAMPLES

TRIALS = "16"
SEED = "3"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from support.cli import invoke

    out = tmp_path_factory.mktemp("mechanisms") / "KRC"
    assert invoke("build", SAMPLES / "cell.yaml", "-o", out).exit_code == 0
    return out


def sweep(built, *vary: str) -> list[dict]:
    """The conditions of a seeded sweep over `vary` (each `KEY=V1,V2`), in grid order."""
    from support.cli import invoke

    args = ["verify", built, "--trials", TRIALS, "--seed", SEED, "--jobs", "2", "--json"]
    for v in vary:
        args += ["--vary", v]
    result = invoke(*args)
    assert result.exit_code == 0, result.output  # no crash, no silent failure
    return json.loads(result.stdout)["conditions"]


# The sweeps run in fixtures: a crash or a silent failure there is an error of the test, never
# taken for the expected failure of a mechanism the model does not have yet.
@pytest.fixture(scope="module")
def black_by_velocity(built):
    return sweep(built, "skill.v_scan=0.2,0.6")


@pytest.fixture(scope="module")
def surfaces_by_velocity(built):
    return sweep(built, "cable.surface=black_tape,white_pvc", "skill.v_scan=0.2,0.6")


@pytest.fixture(scope="module")
def middle_and_far(built):
    # d = 0.06 m (the middle of B1's 15..100 mm) and d = 0.1 m (its far limit)
    return sweep(built, "skill.start.x=100 mm,60 mm", "skill.v_scan=0.4")


def failures(condition: dict) -> int:
    return condition["counts"]["f"] + condition["counts"]["U"]


def eta_error(condition: dict) -> float:
    return abs(condition["grasp_error_mm"]["eta"]["mean"])


@pytest.mark.slow
def test_on_black_tape_successes_do_not_rise_with_the_scan_velocity(black_by_velocity):
    slow, fast = black_by_velocity
    assert slow["counts"]["S"] >= fast["counts"]["S"]
    assert eta_error(slow) < eta_error(fast)  # the latency's error grows with v_S


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="issue 12: white PVC's brighter pulse is wider than black tape's and the too-large "
    "check compares a travel latched in v_S * 12 ms steps with DS_MAX, so a cable that fits is "
    "refused (RES_TOO_LARGE); the model also has one threshold for every surface",
)
def test_a_brighter_surface_gives_a_smaller_error_and_no_more_failures_than_black_tape(
    surfaces_by_velocity,
):
    black_slow, black_fast, white_slow, white_fast = surfaces_by_velocity
    assert eta_error(white_slow) <= eta_error(black_slow)
    assert eta_error(white_fast) <= eta_error(black_fast)
    assert failures(white_slow) <= failures(black_slow)
    assert failures(white_fast) <= failures(black_fast)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="issue 12: B1's spot is a 4 mm disc at every distance and its light does not fall "
    "towards the far limit, so detection there is as crisp as in the middle (the eta error is "
    "even smaller at d = 0.1 m)",
)
def test_the_middle_of_b1s_range_does_better_than_its_far_limit(middle_and_far):
    middle, far = middle_and_far
    assert middle["counts"]["S"] >= far["counts"]["S"]
    assert eta_error(middle) <= eta_error(far)
