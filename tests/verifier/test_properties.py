"""The safety properties of every verify trial (issue 28, docs/properties.md) and scenario files:
their margins in the text and JSON output, `krlgen verify --scenario` and its bad input."""

from __future__ import annotations

import json

import pytest

from support import SAMPLES
from support.cli import exit_code_of

NAMES = [
    "no_push",
    "no_collision",
    "work_window",
    "palm_stop",
    "fits_aperture",
    "force_limit",
    "result_agrees",
]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from support.cli import invoke

    out = tmp_path_factory.mktemp("properties") / "KRC"
    assert invoke("build", SAMPLES / "cell.yaml", "-o", out).exit_code == 0
    return out


def test_a_nominal_pick_holds_every_property_with_its_margin(built, run_cli):
    result = run_cli("verify", built, "--seed", "1", "--json")
    assert exit_code_of(result) == 0, result.output
    props = json.loads(result.stdout)["properties"]
    assert [p["name"] for p in props] == NAMES
    by = {p["name"]: p for p in props}
    assert all(p["held"] and p["margin"] > 0 for p in props)
    # the jaws may graze the cable on the way into the prism, below the 0.5 N tolerance
    assert 0 < by["no_push"]["margin"] <= 1.5
    # a 13 mm cable in a 20 mm aperture: 7 mm to spare, beyond what any wide object could have
    assert by["fits_aperture"]["margin"] == 0.5 + 40 + 7.0
    assert 0 < by["force_limit"]["margin"] < 20  # the grasp pressed it, below the 20 N limit
    assert by["palm_stop"]["line"].startswith("PICK_DLO.src:")
    assert by["result_agrees"]["margin"] == 1.0


def test_the_text_output_lists_the_properties(built, run_cli):
    result = run_cli("verify", built, "--seed", "1")
    lines = result.stdout.splitlines()
    start = lines.index("properties (margin: how far from breaking; 0 or less is broken):")
    shown = lines[start + 1 : start + 1 + len(NAMES)]
    assert [line.split()[0] for line in shown] == NAMES
    assert all(" held " in line for line in shown)


def test_a_scenario_replays_the_same_trial_every_time(built, run_cli, tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "scenario: 1\nseed: 5\ncable: {fixture: {x: 152 mm, y: 247 mm, z: 1100 mm}, "
        "bend: 35 deg, bend_heading: 30 deg}\noperator: {mode: T1, override: 50, "
        "override_changes: [{at: 2 s, override: 100}]}\n"
    )
    first = run_cli("verify", built, "--scenario", scenario, "--json")
    again = run_cli("verify", built, "--scenario", scenario, "--json")
    assert first.stdout == again.stdout
    verdict = json.loads(first.stdout)
    assert verdict["seed"] == 5
    change = [e for e in verdict["events"] if e["kind"] == "override"]
    assert (
        change and change[0]["percent"] == 100 and change[0]["t"] == pytest.approx(2.0, abs=0.012)
    )


@pytest.mark.parametrize(
    "text, where, fragment",
    [
        ("scenario: 2\n", 1, "scenario"),
        ("scenario: 1\ncable: {diameter: -3 mm}\n", 2, "cable.diameter"),
        ("scenario: 1\noperator:\n  override: 150\n", 3, "operator.override"),
        ("scenario: 1\ncall: {v_scan: fast}\n", 2, "call.v_scan"),
        ("scenario: 1\nlaser: on\n", 2, "laser"),
        ("- 1\n", 1, "must be a mapping"),
    ],
)
def test_a_bad_scenario_file_names_its_line_and_exits_2(
    built, run_cli, tmp_path, text, where, fragment
):
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(text)
    result = run_cli("verify", built, "--scenario", scenario)
    assert exit_code_of(result) == 2
    assert f"{scenario}:{where}:" in result.stderr and fragment in result.stderr
    assert "Traceback" not in result.output
    assert "krlgen verify: nothing verified" in result.stderr


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--trials", "3"], "--scenario replays one trial as the file gives it"),
        (["--override", "10"], "--scenario replays one trial as the file gives it"),
        (["--seed", "4"], "--scenario replays the file's seed: not with --seed"),
    ],
)
def test_scenario_with_options_that_contradict_it_is_refused(
    built, run_cli, tmp_path, args, fragment
):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("scenario: 1\n")
    result = run_cli("verify", built, "--scenario", scenario, *args)
    assert exit_code_of(result) == 2
    assert fragment in result.stderr


def test_a_missing_scenario_file_is_bad_input(built, run_cli, tmp_path):
    result = run_cli("verify", built, "--scenario", tmp_path / "nope.yaml")
    assert exit_code_of(result) == 2
    assert f"{tmp_path / 'nope.yaml'}:1:1: error: cannot be read" in result.stderr
