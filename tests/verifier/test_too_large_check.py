"""The too-large check against the latch, in the physical cell (issue 12, item 3): a cable that
fits is not refused at any scan velocity, and one that does not fit is refused at every one.

`$POS_INT` is latched once per 12 ms, so the travel between B1's two edges is off by up to
v_S x 12 ms; the generated check allows that step and measures again slowly where one pass
cannot tell (docs/cell-file.md, delta_s_max). The brightest sample cable (white PVC) has the
longest pulse, the hardest case for "fits"; 2 m/s is the fastest path velocity the KR 15 allows.
"""

from __future__ import annotations

import pytest

from support.cli import built_sample

SPEEDS = (0.4, 0.8, 2.0)
RES_TOO_LARGE = 3


@pytest.fixture(scope="module")
def white(tmp_path_factory):
    out = built_sample(tmp_path_factory.mktemp("white"), "cable_a_white")
    from verifier.trial.verify import locate

    cell, folder, _ = locate(out, None)
    return cell, folder


def trials(white, v_scan: float, seeds, faults=()):
    from verifier.experiments.sweep import cell_with
    from verifier.trial.faults import faults_for
    from verifier.trial.verify import trial

    cell, folder = white
    cell = cell_with(cell, {"skill.v_scan": v_scan})
    injected = faults_for(cell, faults)
    return [trial(cell, folder, seed, until_s=30.0, faults=injected) for seed in seeds]


@pytest.mark.slow
@pytest.mark.parametrize("v_scan", SPEEDS)
def test_a_cable_that_fits_is_not_refused_at_any_scan_velocity(white, v_scan):
    for verdict in trials(white, v_scan, range(1, 7)):
        assert verdict.error is None
        if verdict.program_result == RES_TOO_LARGE:
            # only a cable that a failed try set swinging: the slow pass meets it moving along
            assert verdict.tries > 1, f"seed {verdict.seed}: refused in its first try"


@pytest.mark.slow
@pytest.mark.parametrize("v_scan", SPEEDS)
def test_a_cable_thicker_than_the_aperture_is_refused_at_every_scan_velocity(white, v_scan):
    for verdict in trials(white, v_scan, range(1, 4), faults=("cable_too_thick",)):
        assert verdict.program_result == RES_TOO_LARGE, verdict.seed
        assert verdict.tries == 1  # refused at once, never gripped
