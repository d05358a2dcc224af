"""`krlgen verify --trials N --trial K --report DIR` writes the replay of trial K, as `--report`
of one trial does (issue 16, item 4): the same trial as the sweep's trial K, one replay per
condition, and nothing recorded without --report."""

from __future__ import annotations

import json

import pytest
from PIL import Image

from krlgen.cli.sweeps import replay_names
from krlgen.model.cell import load_cell
from support import SAMPLES
from support.cli import built_sample, exit_code_of
from verifier.experiments.sweep import conditions_of, parse_vary


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("replay"))


def frames_of(path) -> int:
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        return gif.n_frames


@pytest.mark.slow
def test_trial_k_of_a_sweep_writes_the_replay_of_that_trial(tree, tmp_path, run_cli):
    sweep = ["verify", tree, "--trials", "3", "--seed", "2", "--jobs", "1"]
    whole = run_cli(*sweep, "--report", tmp_path / "whole", catch_exceptions=True)
    assert exit_code_of(whole) == 0, whole.output
    assert not list((tmp_path / "whole").glob("replay*"))  # only --trial K records its trial
    replayed = run_cli(*sweep, "--trial", "1", "--report", tmp_path / "k", catch_exceptions=True)
    assert exit_code_of(replayed) == 0, replayed.output
    assert frames_of(tmp_path / "k" / "replay.gif") > 1
    # The recorded trial is the sweep's trial 1, result for result ...
    (row,) = json.loads((tmp_path / "k" / "trials.json").read_text())
    assert row == json.loads((tmp_path / "whole" / "trials.json").read_text())[1]
    # ... and frame for frame the trial `verify --seed` of its seed replays alone.
    alone = run_cli("verify", tree, "--seed", row["seed"], "--report", tmp_path / "alone")
    assert exit_code_of(alone) == 0, alone.output
    gif = (tmp_path / "k" / "replay.gif").read_bytes()
    assert gif == (tmp_path / "alone" / "replay.gif").read_bytes()


@pytest.mark.slow
def test_trial_k_of_several_conditions_writes_a_replay_of_each(tree, tmp_path, run_cli):
    report = tmp_path / "r"
    result = run_cli(
        "verify",
        tree,
        "--trials",
        "2",
        "--trial",
        "0",
        "--vary",
        "skill.v_scan=0.2,0.3",
        "--report",
        report,
        catch_exceptions=True,
    )
    assert exit_code_of(result) == 0, result.output
    names = sorted(p.name for p in report.glob("replay*"))
    assert names == ["replay_0_skill.v_scan=0.2.gif", "replay_1_skill.v_scan=0.3.gif"]
    assert all(frames_of(report / name) > 1 for name in names)
    slow, fast = ((report / name).read_bytes() for name in names)
    assert slow != fast


def test_trial_k_without_a_report_records_nothing(tree, run_cli, monkeypatch):
    # A replay costs seconds of rendering: without --report not even a recorder is made.
    def refused(*args, **kwargs):
        raise AssertionError("a trial was recorded without --report")

    monkeypatch.setattr("verifier.trial.report.TrialRecorder", refused)
    result = run_cli("verify", tree, "--trials", "2", "--trial", "1", catch_exceptions=True)
    assert exit_code_of(result) == 0, result.output


def test_replays_are_named_by_what_differs_between_the_conditions():
    cell = load_cell(SAMPLES / "cell.yaml")
    vary = ("skill.v_scan=0.2 m/s,0.3", "skill.recheck_empty_scan=false")
    assert replay_names(conditions_of(cell, parse_vary(vary))) == [
        "replay_0_skill.v_scan=0.2_m_s.gif",
        "replay_1_skill.v_scan=0.3.gif",
    ]
    assert replay_names(conditions_of(cell, [])) == ["replay.gif"]
    eleven = parse_vary(("skill.v_scan=" + ",".join(f"0.{n + 10}" for n in range(11)),))
    names = replay_names(conditions_of(cell, eleven))
    assert (
        names[0] == "replay_00_skill.v_scan=0.1.gif"
        and names[10] == "replay_10_skill.v_scan=0.2.gif"
    )
