"""The generated skill on the physical cell as it is brought into service (issue 13): in T1 at
10 % override, and with the operator stopping the program between B1's two edges. Both failed
before the guard knew the override and looked at the travel: the guard's time ran out while the
robot was slow or standing, and the scan ended in RES_TOO_LARGE."""

from __future__ import annotations

import json

import pytest

from support.cli import built_sample, invoke


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("commissioning"))


def verdict(built, *args: str) -> dict:
    result = invoke("verify", built, "--seed", "1", "--json", *args)
    assert result.exit_code in (0, 1), result.output
    return json.loads(result.stdout)


@pytest.mark.slow
def test_t1_at_10_percent_picks_the_cable_where_100_percent_does(built):
    full = verdict(built)
    slow = verdict(built, "--mode", "T1", "--override", "10")
    assert full["outcome"] == slow["outcome"] == "S" and slow["agrees"]
    # the same grasp within the sensor's speed-dependent error (v_S x 29 ms at 0.2 m/s)
    assert abs(slow["grasp_error_mm"]["eta"] - full["grasp_error_mm"]["eta"]) < 5.8
    assert slow["cycle_time_s"] > 5 * full["cycle_time_s"]


@pytest.mark.slow
def test_an_operator_stop_between_b1s_edges_does_not_make_the_cable_too_large(built):
    # seed 1: B1's first edge at 0.98 s, its second at 1.02 s at 0.2 m/s
    stopped = verdict(built, "--stop", "1.0:2")
    assert stopped["outcome"] == "S" and stopped["program_result_name"] == "RES_OK"
    kinds = [e["kind"] for e in stopped["events"]]
    assert "operator_stop" in kinds and "operator_start" in kinds


@pytest.mark.slow
def test_commissioning_runs_t1_at_10_and_100_then_aut_each_with_an_operator_stop(built):
    result = invoke("verify", built, "--commissioning", "--seed", "1", "--json")
    assert result.exit_code == 0, result.output
    stages = json.loads(result.stdout)["stages"]
    assert [(s["mode"], s["override"]) for s in stages] == [("T1", 10), ("T1", 100), ("AUT", 100)]
    for stage in stages:
        assert stage["passed"] and stage["verdict"]["outcome"] == "S"
        kinds = [e["kind"] for e in stage["verdict"]["events"]]
        assert kinds.count("operator_stop") == 1 and kinds.count("operator_start") == 1
        assert 0.0 <= stage["stop_at_s"] <= stage["verdict"]["cycle_time_s"]
    text = invoke("verify", built, "--commissioning", "--seed", "1").stdout.splitlines()
    assert len(text) == 5 and text[-1].startswith("commissioning: 3 of 3 stages passed")


def test_commissioning_takes_no_other_run_options(built):
    result = invoke("verify", built, "--commissioning", "--override", "50")
    assert result.exit_code == 2
    assert "--commissioning runs its own stages" in result.stderr
