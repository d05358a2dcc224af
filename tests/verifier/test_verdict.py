"""The verdict of a trial: S, f or U from the cell's grasp state, and the program's word on it."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from krlgen.model.cell import load_cell
from support import SAMPLES
from verifier.cell.physical_cell import GraspState
from verifier.trial.verdict import classify, grasp_error, verdict_of

CELL = load_cell(SAMPLES / "cell.yaml")


def grasp(held=True, in_prism=True, struck=False, where=(0.0, 0.0)) -> GraspState:
    return GraspState(
        held=held,
        in_prism=in_prism,
        cable_xy_mm=(150.0, 250.0),
        cable_in_jaws_mm=where,
        jaw_gap_mm=12.0,
        max_contact_force_n=8.0,
        jaw_touched_before_grip=struck,
        palm_touched=False,
    )


@dataclass
class Finished:
    """A finished run as verdict_of reads it (verifier.controller.krc.RunResult's fields)."""

    time_s: float = 2.5
    error: object = None
    events: tuple = ()


def test_held_in_the_prism_is_successful():
    assert classify(grasp())[0] == "S"


def test_a_jaw_striking_the_cable_first_and_off_the_prism_is_a_false_grip():
    outcome, why = classify(grasp(struck=True, in_prism=False))
    assert outcome == "f" and "a jaw struck the cable before the grip" in why


def test_a_touch_on_the_way_that_leaves_the_cable_in_the_prism_is_successful():
    assert classify(grasp(struck=True))[0] == "S"


def test_held_off_the_prism_is_a_false_grip():
    assert classify(grasp(in_prism=False))[0] == "f"


def test_not_held_is_unsuccessful():
    assert classify(grasp(held=False, in_prism=False, where=None))[0] == "U"


def test_success_reported_while_nothing_is_held_is_a_silent_failure():
    v = verdict_of(
        CELL,
        3,
        Finished(),
        {"PICK_RESULT": 1, "P_GRIP": {"X": 150.0, "Y": 250.0}},
        grasp(held=False, in_prism=False, where=None),
    )
    assert v.silent_failure and not v.agrees and v.outcome == "U"


def test_a_reported_failure_with_nothing_held_agrees():
    v = verdict_of(
        CELL, 3, Finished(), {"PICK_RESULT": 2}, grasp(held=False, in_prism=False, where=None)
    )
    assert v.agrees and not v.silent_failure and v.program_result_name == "RES_NOTHING"


def test_grasp_error_is_split_along_eta_and_xi():
    # The sample cell scans along base Y (eta) and feeds along base X (xi).
    error = grasp_error(CELL, {"X": 152.0, "Y": 247.0}, (150.0, 250.0))
    assert error == pytest.approx({"eta": -3.0, "xi": 2.0})
