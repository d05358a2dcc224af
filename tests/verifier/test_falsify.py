"""`krlgen falsify` (issue 28): the search over a cell's envelope, its counterexamples shrunk and
written as scenario files, `krlgen verify --scenario` replaying them, the journal and --resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

from support import ROOT, SAMPLES
from support.cli import HeldCommand, exit_code_of
from verifier.trial.properties import PROPERTIES

CELLS = ROOT / "tests" / "cells"


def build(run_cli, cell, out):
    assert run_cli("build", cell, "-o", out).exit_code == 0
    return out


@pytest.fixture
def sample(tmp_path, run_cli):
    return build(run_cli, SAMPLES / "cell.yaml", tmp_path / "KRC")


def test_a_search_that_breaks_nothing_says_so_and_exits_0(sample, run_cli):
    result = run_cli("falsify", sample, "--budget", "3", "--property", "force_limit", "--jobs", "1")
    assert exit_code_of(result) == 0, result.output
    assert "force_limit: none found in 3 trials (a search, not a proof)" in result.stdout
    # the envelope searched is named, one dimension a line
    assert "  fixture.y: 240..260 mm" in result.stdout
    assert "  mode: T1, T2, AUT" in result.stdout


def test_json_holds_every_property_and_the_trials(sample, run_cli):
    result = run_cli("falsify", sample, "--budget", "2", "--jobs", "1", "--json")
    assert exit_code_of(result) == 0, result.output
    out = json.loads(result.stdout)
    assert out["trials"] == 2 and out["budget"] == 2 and out["strategy"] == "guided"
    assert list(out["properties"]) == list(PROPERTIES)  # their names: test_properties.py
    for entry in out["properties"].values():
        assert entry["broken"] is False and entry["counterexample"] is None
        assert entry["smallest_margin"] > 0


def test_the_journal_resumes_without_running_a_trial_again(sample, run_cli, tmp_path):
    report = tmp_path / "search"
    args = ("falsify", sample, "--budget", "3", "--jobs", "1", "--seed", "2", "--json")
    first = run_cli(*args, "--report", report)
    assert exit_code_of(first) == 0, first.output
    journal = (report / "falsify.jsonl").read_text()
    assert len(journal.splitlines()) == 1 + 3  # the header and a line per trial
    again = run_cli(*args, "--report", report, "--resume")
    assert exit_code_of(again) == 0, again.output
    assert "resumed: 3 trials already done" in again.stderr
    assert (report / "falsify.jsonl").read_text() == journal  # nothing run, nothing written
    assert json.loads(again.stdout) == json.loads(first.stdout)
    other = run_cli(*args[:-1], "--seed", "3", "--report", report, "--resume")
    assert exit_code_of(other) == 2
    assert "is the journal of another search (its seed differ)" in other.stderr


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--property", "no_such"], "'no_such' is no property; the properties are no_push"),
        (["--resume"], "--resume needs --report DIR"),
        (["--budget", "0"], "0 is not in the range"),
        (["--strategy", "random"], "'random' is not one of 'guided', 'uniform'"),
    ],
)
def test_bad_options_are_refused_with_exit_2(sample, run_cli, args, fragment):
    result = run_cli("falsify", sample, *args)
    assert exit_code_of(result) == 2
    assert fragment in result.output


def test_a_cell_file_where_the_tree_belongs_is_bad_input(run_cli):
    result = run_cli("falsify", SAMPLES / "cell.yaml")
    assert exit_code_of(result) == 2
    assert "this is a cell file, not a built tree: build it first" in result.stderr
    assert "krlgen falsify: nothing searched" in result.stderr


@pytest.mark.slow
def test_it_finds_the_rescan_strip_shrinks_it_and_the_scenario_replays(tmp_path, run_cli):
    """(a): the corners come first; the plug's low end along eta is in the strip B1 never saw."""
    krc = build(run_cli, CELLS / "falsify_a_rescan_strip.yaml", tmp_path / "KRC")
    report = tmp_path / "search"
    result = run_cli(
        "falsify",
        krc,
        "--property",
        "no_push",
        "--budget",
        "5",
        "--jobs",
        "1",
        "--seed",
        "1",
        "--report",
        report,
    )
    assert exit_code_of(result) == 1, result.output
    assert "no_push: BROKEN, first in trial 3" in result.stdout
    assert "an open jaw pushed the cable" in result.stdout
    found = json.loads((report / "falsify.json").read_text())["properties"]["no_push"]
    scenario = report / "counterexample_no_push.yaml"
    text = scenario.read_text()
    assert text.startswith("# krlgen falsify: a trial that breaks no_push\n")
    assert "property: no_push" in text
    # shrunk: the operator's actions are gone, the plug moved back as far as it still breaks
    assert "override_changes" not in text and "stops" not in text
    replay = run_cli("verify", krc, "--scenario", scenario, "--json")
    assert exit_code_of(replay) == 1
    replayed = {p["name"]: p for p in json.loads(replay.stdout)["properties"]}
    assert replayed["no_push"]["margin"] == found["counterexample"]["margin"]
    assert replayed["no_push"]["line"] == found["counterexample"]["line"]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX signals")
def test_ctrl_c_mid_search_says_how_far_and_resume_finishes_it(sample, run_cli, tmp_path):
    """Held once the search's first trial is journaled (tests/support/held.py), Ctrl-C ends it
    with one line and exit 130; the journal holds that trial, and --resume runs the rest to the
    result of a search never interrupted."""
    report = tmp_path / "search"
    search = ["falsify", str(sample), "--budget", "3", "--seed", "2", "--jobs", "1", "--json"]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE, "text": True}
    with HeldCommand("falsified:1", *search, "--report", str(report), **quiet) as held:
        held.wait_held()
        os.killpg(held.pid, signal.SIGINT)
        _, err = held.process.communicate(timeout=60)
    assert held.process.returncode == 130, err
    assert err.strip().splitlines()[-1] == (
        f"krlgen falsify: interrupted after 1 trials; they are in {report / 'falsify.jsonl'}: "
        "the same command with --resume goes on from there"
    )
    assert "Traceback" not in err
    assert len((report / "falsify.jsonl").read_text().splitlines()) == 1 + 1
    resumed = run_cli(*search, "--report", report, "--resume")
    assert exit_code_of(resumed) == 0, resumed.output
    assert "resumed: 1 trials already done" in resumed.stderr
    whole = run_cli(*search, "--report", tmp_path / "whole")
    assert json.loads(resumed.stdout) == json.loads(whole.stdout)


@pytest.mark.parametrize(
    "envelope, where, message",
    [
        ("  operator: {override: [50, 10]}\n", "envelope.operator.override", "50 is above 10"),
        ("  operator: {override: [0, 100]}\n", "envelope.operator.override.0", "greater than"),
        ("  v_scan: [0.2 m/s]\n", "envelope.v_scan", "at least 2 items"),
        (
            "  objects:\n    - {diameter: [25 mm, 20 mm]}\n",
            "envelope.objects.0.diameter",
            "25 is above 20",
        ),
        ("  start_tolerance: {y: -5 mm}\n", "envelope.start_tolerance.y", "at least 0 mm"),
        ("  operator: {modes: [EX]}\n", "envelope.operator.modes.0", "T1"),
    ],
)
def test_a_bad_envelope_is_refused_at_its_line(
    run_cli, tmp_path, sample_text, envelope, where, message
):
    cell = tmp_path / "cell.yaml"
    cell.write_text(sample_text + "\nenvelope:\n" + envelope)
    line = sample_text.count("\n") + 2 + envelope.count("\n")  # the envelope's last line
    result = run_cli("build", cell, "-o", tmp_path / "KRC")
    assert exit_code_of(result) == 2
    finding = next(f for f in result.stderr.splitlines() if f": error: {where}: " in f)
    assert finding.startswith(f"{cell}:{line}:") and message in finding
    assert not (tmp_path / "KRC").exists()
