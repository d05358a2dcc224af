"""B1 as an energetic diffuse sensor (verifier.cell.barriers), checked against the facts it is
built from: the data sheet's two range ends on the white card, the spot that grows with the
distance, the range a darker surface loses, the sensitivity a technician teaches, and the pulsed
evaluation that becomes late and unreliable with little excess gain. Each test would fail if the
mechanism were taken out of the model; none compares with an outcome of a trial."""

from __future__ import annotations

import math

import numpy as np
import pytest

from krlgen.model.cell import B1_SPOTS, load_cell
from support import SAMPLES
from verifier.cell.barriers import (
    WHITE_CARD,
    BundleCoverage,
    ReflexGain,
    ReflexOptics,
    ReflexSwitching,
    bundle_wires,
    coverage,
    taught_sensitivity,
)

OPTICS = ReflexOptics()
GAIN = ReflexGain(OPTICS, 15.0, 100.0)


def card(d_mm: float, remission: float = WHITE_CARD) -> float:
    """The excess gain at maximum sensitivity of a flat card filling the spot at `d_mm`."""
    return GAIN(remission, 1.0, d_mm)


def test_the_white_card_switches_at_both_ends_of_the_data_sheets_range():
    # range_max is where the card still switches at maximum sensitivity, with the gain E1 gives
    # B1 over its 100 mm; range_min is where the fields of emitter and receiver start to overlap
    assert card(100.0) == pytest.approx(OPTICS.gain_max)
    assert card(15.0) == pytest.approx(1.0, rel=1e-3)
    assert card(8.0) < 1.0  # in front of range_min: blind
    assert card(40.0) > card(15.0) and card(40.0) > card(100.0)  # best in between


def test_the_spot_grows_with_the_distance_and_a_cable_covers_less_of_it():
    near, far = OPTICS.spot_radius_mm(20.0, 100.0), OPTICS.spot_radius_mm(100.0, 100.0)
    assert near < far
    assert coverage(far, 13.0)(0.0) < coverage(near, 13.0)(0.0)


@pytest.mark.parametrize("remission", [0.6, 0.35, 0.18])
def test_a_darker_surface_loses_range_as_a_makers_reduction_factor_says(remission):
    # The distance at which a card switches at maximum sensitivity, against the white card's:
    # light falling as 1/d^2 would make the factor sqrt(remission / 0.9); the fields' overlap,
    # which shrinks towards the lens, makes it smaller, but never as small as the remission
    def reach(rho: float) -> float:
        d = np.linspace(40.0, 400.0, 3601)
        return float(d[np.argmax([card(x, rho) < 1.0 for x in d])])

    factor = reach(remission) / reach(WHITE_CARD)
    assert remission / WHITE_CARD < factor < math.sqrt(remission / WHITE_CARD)


def test_the_sensitivity_is_taught_with_reserve_on_a_bright_cable_and_at_most_the_maximum():
    white = load_cell(SAMPLES / "cable_a_white.yaml")
    black = load_cell(SAMPLES / "cell.yaml")
    d = white.scan_distance
    bright = taught_sensitivity(OPTICS, GAIN, white.cable, d)
    dark = taught_sensitivity(OPTICS, GAIN, black.cable, d)
    assert bright < 1.0 and dark == 1.0  # black tape at 80 mm has less than the reserve
    front = d - white.cable.diameter / 2
    share = coverage(OPTICS.spot_radius_mm(front, 100.0), white.cable.diameter)(0.0)
    reached = bright * GAIN(OPTICS.remission["white_pvc"], share, front)
    assert reached == pytest.approx(OPTICS.teach_reserve)


def crossing(
    peak: float, v_mm_s: float, seeds: int = 200, noise: float = 0.05, hysteresis: float = 0.15
):
    """B1's output for a 13 mm cable passing its spot at 73.5 mm with `peak` excess gain in the
    middle, over `seeds` pulse phases and noise draws: the mean middle of the two edges (mm,
    after the cable's centre) and the share of passes it switched at all."""
    optics = ReflexOptics(noise=noise, hysteresis=hysteresis)
    shape = coverage(optics.spot_radius_mm(73.5, 100.0), 13.0)
    middles, seen = [], 0
    for seed in range(seeds):
        b1 = ReflexSwitching(optics, np.random.default_rng(seed))
        dt, edges = 0.004, []
        for k in range(1, 200):
            t = k * dt

            def light(u: float, t=t, dt=dt) -> float:
                y = -20.0 + v_mm_s * (t - dt + u * dt)
                return peak * shape(y) / shape(0.0)

            edges += [-20.0 + v_mm_s * s.time_s for s in b1.sample(t, dt, light)]
        if len(edges) >= 2:
            seen += 1
            middles.append((edges[0] + edges[1]) / 2)
    return float(np.mean(middles)), seen / seeds


def test_with_more_excess_gain_the_middle_of_the_edges_lags_less():
    # the pulses near the threshold are missed or come late: the less light, the longer the
    # output waits on both edges, and both delays move the middle along the motion
    lags = [crossing(peak, 200.0)[0] for peak in (1.2, 1.4, 2.0, 3.0)]
    assert lags == sorted(lags, reverse=True)
    assert lags[0] - lags[-1] > 0.2  # mm at 0.2 m/s


def test_well_above_the_threshold_the_delay_is_the_pulses_and_within_the_data_sheets_maximum():
    # (Without hysteresis: switching off at a lower light moves the middle along the motion too.)
    middle, seen = crossing(10.0, 200.0, seeds=50, noise=0.0, hysteresis=0.0)
    assert seen == 1.0
    delay_s = middle / 200.0
    n, period = OPTICS.pulses, OPTICS.pulse_period_s
    assert (n - 1) * period <= delay_s <= n * period <= 0.015


def test_near_the_threshold_a_fast_pulse_is_missed():
    # 5 % above the threshold at its peak, the cable keeps the light above it only briefly at
    # 0.8 m/s: with the noise, three pulses in a row often do not agree.
    _, clear = crossing(2.0, 800.0)
    _, marginal = crossing(1.05, 800.0)
    assert clear == 1.0 and marginal < 0.9


def bundle_light(spot_radius_mm: float, twist: float) -> np.ndarray:
    wires = bundle_wires(6, 3.5, 12.0, twist, [1.0] * 6)
    light = BundleCoverage(spot_radius_mm, wires)
    return np.array([light(y) for y in np.linspace(-4.0, 4.0, 161)])


def test_a_laser_spot_falls_between_the_wires_of_a_bundle_an_infrared_spot_covers():
    lens, far = B1_SPOTS["laser"]
    laser_optics = ReflexOptics(spot_diameter_lens_mm=lens, spot_diameter_far_mm=far)
    laser = laser_optics.spot_radius_mm(73.5, 100.0)  # under 1 mm across
    infrared = OPTICS.spot_radius_mm(73.5, 100.0)
    twists = np.linspace(0.0, math.pi / 3, 13)
    laser_dips = [bundle_light(laser, t).min() / bundle_light(laser, t).max() for t in twists]
    ir_dips = [bundle_light(infrared, t).min() / bundle_light(infrared, t).max() for t in twists]
    # taught to a reserve of 2 at the peak, B1 switches off below 0.85 / 2 of it
    off = (1.0 - OPTICS.hysteresis) / OPTICS.teach_reserve
    assert min(laser_dips) < off  # at some turns of the bundle the laser sees through a gap
    assert min(ir_dips) > off  # the infrared spot never does


def test_one_wire_is_the_round_cable():
    wires = bundle_wires(1, 13.0, 13.0, 0.0, [1.0])
    for spot in (1.0, 5.0):
        one, round_cable = BundleCoverage(spot, wires), coverage(spot, 13.0)
        for y in (0.0, 3.0, 7.0):
            assert one(y) == pytest.approx(round_cable(y), abs=0.01)


def test_black_tapes_light_is_what_e1_pins_whatever_its_remission():
    # E1 pins B1's gain on black tape (gain_black_tape); the tape's remission, a plausible range,
    # then sets the gain of every other surface, and leaves black tape's light alone.
    from verifier.experiments.sweep import cell_with
    from verifier.trial.verify import sim_parameters

    cell = load_cell(SAMPLES / "cell.yaml")
    lights = {}
    for remission in (0.2, 0.35, 0.5):
        varied = cell_with(cell, {"simulation.b1.remission_black_tape": remission})
        optics = sim_parameters(varied)["reflex"]
        gain = ReflexGain(optics, 15.0, 100.0)
        lights[remission] = (gain(remission, 0.9, 73.5), gain(0.88, 0.9, 73.5))
    black = [b for b, _ in lights.values()]
    white = [w for _, w in lights.values()]
    # to within 1 %: B1's gain also sets, through range_min, how the fields overlap
    assert max(black) / min(black) < 1.01
    assert white[0] > white[1] > white[2]  # a darker black tape means a more sensitive B1
