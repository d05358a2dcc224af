"""The model's own uncertainty: `krlgen verify --model-uncertainty` draws the parameters no data
sheet gives (the cell file's simulation.uncertainty) per trial, seeded, and says which of them
moves the S rate most."""

from __future__ import annotations

import json

import pytest

from krlgen.model.cell import MODEL_UNCERTAINTY, load_cell
from krlgen.model.diagnostics import InputError
from support import SAMPLES, mutate
from verifier.experiments.sweep import TrialResult
from verifier.experiments.uncertainty import draw, sensitivity

CELL = load_cell(SAMPLES / "cell.yaml")


def test_each_trial_draws_every_uncertain_parameter_inside_its_range_the_same_for_the_seed():
    first, again, other = draw(CELL, 1, 0, 0), draw(CELL, 1, 0, 0), draw(CELL, 1, 0, 1)
    assert first == again and first != other
    for key, value in first.items():
        low, high = MODEL_UNCERTAINTY[key.removeprefix("simulation.")]
        assert low <= value <= high


def test_only_the_cables_own_remission_is_drawn_and_a_varied_key_is_not():
    drawn = draw(CELL, 1, 0, 0, fixed={"simulation.jaw_friction": 1.0})
    assert "simulation.b1.remission_black_tape" in drawn  # the sample's cable is black
    assert "simulation.b1.remission_white_pvc" not in drawn
    assert "simulation.jaw_friction" not in drawn
    # the other keys keep their draws when one is fixed: each key has its place in the stream
    free = draw(CELL, 1, 0, 0)
    assert {k: v for k, v in free.items() if k != "simulation.jaw_friction"} == drawn


def test_sensitivity_compares_the_s_rate_in_the_lower_and_upper_third_of_each_range():
    def result(k: int, friction: float, outcome: str) -> TrialResult:
        return TrialResult(0, k, k, outcome, model={"simulation.jaw_friction": friction})

    results = [result(0, 0.65, "f"), result(1, 0.7, "f"), result(2, 1.0, "S")]
    results += [result(3, 1.45, "S"), result(4, 1.5, "S"), result(5, 1.4, "U")]
    table = sensitivity(CELL, results)
    assert table["trials"] == 6
    (row,) = [r for r in table["parameters"] if r["key"] == "simulation.jaw_friction"]
    assert row["range"] == [0.6, 1.5]
    assert (row["low"]["trials"], row["low"]["S"]) == (2, 0.0)  # 0.6 .. 0.9
    assert (row["high"]["trials"], row["high"]["S"]) == (3, pytest.approx(2 / 3))  # 1.2 .. 1.5
    assert row["effect"] == pytest.approx(2 / 3)


def test_a_sweep_with_model_uncertainty_says_which_parameter_moves_s_most(tmp_path, run_cli):
    krc = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", krc).exit_code == 0
    args = ["verify", krc, "--trials", "6", "--seed", "2", "--jobs", "2", "--json"]
    plain = json.loads(run_cli(*args).stdout)["conditions"][0]
    result = run_cli(*args, "--model-uncertainty")
    assert result.exit_code == 0, result.output
    drawn = json.loads(result.stdout)["conditions"][0]
    assert "model_uncertainty" not in plain  # the sweep as it was without the option
    table = drawn["model_uncertainty"]
    assert table["trials"] == 6
    effects = [abs(r["effect"] or 0.0) for r in table["parameters"]]
    assert effects == sorted(effects, reverse=True)
    assert {r["key"] for r in table["parameters"]} == {
        f"simulation.{k}" for k in MODEL_UNCERTAINTY if not k.startswith("b1.remission_")
    } | {"simulation.b1.remission_black_tape"}
    text = run_cli(*args[:-1], "--model-uncertainty").stdout
    assert "  model: simulation." in text


def test_faults_all_refuses_model_uncertainty(tmp_path, run_cli):
    krc = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", krc).exit_code == 0
    result = run_cli("verify", krc, "--faults", "all", "--model-uncertainty")
    assert result.exit_code == 2
    assert "--model-uncertainty" in result.stderr


@pytest.mark.parametrize(
    "ranges, key, fragment",
    [
        ("{b1.spot_diameter_far: [9, 3]}", "b1.spot_diameter_far", "must start with its low end"),
        ("{b1.nonsense: [1, 2]}", "b1.nonsense", "is no number of the simulation section"),
        (
            "{b1.spot_diameter_far: [0, 3]}",
            "b1.spot_diameter_far",
            "0 is not a value b1.spot_diameter_far may take",
        ),
    ],
    ids=["high before low", "no such key", "outside the key's own bounds"],
)
def test_a_bad_uncertainty_range_is_refused_with_its_key(ranges, key, fragment, tmp_path):
    text = (SAMPLES / "cell.yaml").read_text(encoding="utf-8")
    text = mutate(text, "cable:\n", f"simulation:\n  uncertainty: {ranges}\n\ncable:\n")
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as raised:
        load_cell(cell_file)
    (finding,) = raised.value.findings
    assert finding.key == f"simulation.uncertainty.{key}" and fragment in finding.message


def test_the_outcome_picture_shows_the_spread_the_model_does_not_know(tmp_path, run_cli):
    import matplotlib.image
    import numpy as np

    krc = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", krc).exit_code == 0

    def blue_pixels(*options) -> int:
        report = tmp_path / f"report{len(options)}"
        args = ["verify", krc, "--trials", "6", "--seed", "2", "--report", report, *options]
        assert run_cli(*args).exit_code == 0
        image = matplotlib.image.imread(report / "outcomes.png")[:, :, :3]
        blue = np.array([0x1F, 0x5F, 0xA8]) / 255.0  # the colour of the model's spread
        return int((np.abs(image - blue).max(axis=2) < 0.05).sum())

    assert blue_pixels() == 0
    assert blue_pixels("--model-uncertainty") > 100
