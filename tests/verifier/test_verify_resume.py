"""`krlgen verify ... --report DIR --resume` (issue 16, item 2): a sweep with a report journals
each trial as it finishes (DIR/trials.jsonl); a study interrupted by Ctrl-C is finished by
`--resume` without running its finished trials again, with the JSON and the report of a study
that was never interrupted."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

from support.cli import HeldCommand, built_sample, exit_code_of


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("resume"))


def journal_lines(report: Path) -> list[dict]:
    """The whole lines of DIR/trials.jsonl: the header, then a result per line."""
    data = (report / "trials.jsonl").read_bytes()
    return [json.loads(line) for line in data.split(b"\n")[:-1]]


def counted_trials(monkeypatch) -> list:
    """The trials run in this process from now on (a sweep with --jobs 1 runs them here)."""
    from verifier.experiments import sweep

    ran = []
    real = sweep.run_trial
    monkeypatch.setattr(sweep, "run_trial", lambda job: ran.append(job[2:4]) or real(job))
    return ran


def test_a_sweep_with_a_report_journals_every_trial(tree, tmp_path, run_cli):
    report = tmp_path / "r"
    result = run_cli(
        "verify", tree, "--trials", "2", "--seed", "3", "--jobs", "1", "--report", report
    )
    assert exit_code_of(result) == 0, result.output
    header, *rows = journal_lines(report)
    assert header["seed"] == 3 and header["trials"] == 2
    assert sorted((r["condition"], r["trial"]) for r in rows) == [(0, 0), (0, 1)]
    table = json.loads((report / "trials.json").read_text())
    assert [r["seed"] for r in table] == [r["seed"] for r in rows]


def test_a_resumed_study_gives_the_json_and_report_of_an_uninterrupted_one(
    tree, tmp_path, run_cli, monkeypatch
):
    # Coverage and the model's draws come back from the journal too.
    study = [tree, "--trials", "2", "--seed", "5", "--vary", "skill.v_scan=0.2,0.3"]
    study += ["--coverage", "--model-uncertainty", "--json", "--jobs", "1"]
    whole = run_cli("verify", *study, "--report", tmp_path / "whole", catch_exceptions=True)
    broke = any(
        p["broken"]
        for c in json.loads(whole.stdout)["conditions"]
        for p in c["properties"].values()
    )
    assert exit_code_of(whole) == (1 if broke else 0), whole.output
    # As if interrupted after three trials, the third line cut short as it was written.
    (tmp_path / "cut").mkdir()
    lines = (tmp_path / "whole" / "trials.jsonl").read_bytes().split(b"\n")
    kept = b"\n".join(lines[:3]) + b"\n" + lines[3][:40]
    (tmp_path / "cut" / "trials.jsonl").write_bytes(kept)
    ran = counted_trials(monkeypatch)
    resumed = run_cli(
        "verify", *study, "--report", tmp_path / "cut", "--resume", catch_exceptions=True
    )
    assert exit_code_of(resumed) == exit_code_of(whole), resumed.output
    assert "resumed: 2 of 4 trials already done" in resumed.stderr
    assert "the last line of" in resumed.stderr and "was cut short" in resumed.stderr
    done_before = {(r["condition"], r["trial"]) for r in journal_lines(tmp_path / "cut")[1:3]}
    assert len(ran) == 2 and not done_before & set(ran)
    assert resumed.stdout == whole.stdout
    for name in ("trials.json", "trials.csv", "coverage/PICK_DLO.src.txt"):
        assert (tmp_path / "cut" / name).read_text() == (tmp_path / "whole" / name).read_text()


def test_resuming_a_finished_study_runs_nothing(tree, tmp_path, run_cli, monkeypatch):
    study = ["verify", tree, "--trials", "2", "--seed", "6", "--jobs", "1", "--json"]
    first = run_cli(*study, "--report", tmp_path / "r")
    ran = counted_trials(monkeypatch)
    again = run_cli(*study, "--report", tmp_path / "r", "--resume")
    assert exit_code_of(again) == 0
    assert ran == []
    assert "resumed: 2 of 2 trials already done" in again.stderr
    assert again.stdout == first.stdout


def test_without_resume_the_journal_there_is_replaced(tree, tmp_path, run_cli):
    report = tmp_path / "r"
    run_cli("verify", tree, "--trials", "2", "--seed", "1", "--jobs", "1", "--report", report)
    run_cli("verify", tree, "--trials", "1", "--seed", "2", "--jobs", "1", "--report", report)
    header, *rows = journal_lines(report)
    assert (header["seed"], header["trials"], len(rows)) == (2, 1, 1)


def test_resume_without_a_journal_runs_the_whole_study_and_says_so(tree, tmp_path, run_cli):
    report = tmp_path / "new"
    result = run_cli("verify", tree, "--trials", "1", "--jobs", "1", "--report", report, "--resume")
    assert exit_code_of(result) == 0, result.output
    assert f"note: --resume: {report / 'trials.jsonl'} holds no study yet: running all of it" in (
        result.stderr
    )
    assert len(journal_lines(report)) == 2


@pytest.fixture(scope="module")
def journal_of_a_study(tree, tmp_path_factory) -> Path:
    """The journal of `verify TREE --trials 2 --seed 1 --report DIR`."""
    from support.cli import invoke

    report = tmp_path_factory.mktemp("study")
    result = invoke(
        "verify", tree, "--trials", "2", "--seed", "1", "--jobs", "1", "--report", report
    )
    assert result.exit_code == 0, result.output
    return report / "trials.jsonl"


@pytest.mark.parametrize(
    "change, said",
    [
        (["--seed", "2"], "--seed: 1 there, 2 here"),
        (["--trials", "3"], "--trials: 2 there, 3 here"),
        (["--vary", "skill.v_scan=0.25"], "--vary: none there, skill.v_scan=0.25 here"),
        (["--fault", "b1_dead"], "--fault: none there, b1_dead here"),
        (["--coverage"], "--coverage: not given there, given here"),
        (["--override", "50"], "--mode/--override/--stop: none there, operation.override=50 here"),
    ],
)
def test_resuming_another_study_is_refused_in_one_line(
    tree, journal_of_a_study, tmp_path, run_cli, change, said
):
    path = tmp_path / "r" / "trials.jsonl"
    path.parent.mkdir()
    shutil.copy(journal_of_a_study, path)
    options = {"--trials": "2", "--seed": "1"}
    options.update(dict(zip(change[::2], change[1::2] or [None])))
    args = [x for kv in options.items() for x in kv if x is not None]
    result = run_cli(
        "verify", tree, *args, "--report", path.parent, "--resume", catch_exceptions=True
    )
    assert exit_code_of(result) == 2
    *notes, line = result.stderr.splitlines()
    assert all(n.startswith("note: ") for n in notes)  # --fault's: every trial has it injected
    assert line == (
        f"krlgen verify: --resume: {path} is the journal of another study: {said}; run "
        "without --resume to start the study over"
    )
    assert result.stdout == "" and path.read_bytes() == journal_of_a_study.read_bytes()


def test_resuming_after_the_program_changed_is_refused(tmp_path, run_cli):
    tree = built_sample(tmp_path)
    study = ["verify", tree, "--trials", "1", "--jobs", "1", "--report", tmp_path / "r"]
    run_cli(*study)
    program = tree / "R1" / "Program" / "PICK_DLO.src"
    program.write_bytes(program.read_bytes().replace(b"\r\n", b" ; edited\r\n", 1))
    result = run_cli(*study, "--resume", catch_exceptions=True)
    assert exit_code_of(result) == 2
    assert "the program is not the one it ran (built again or edited since)" in result.stderr


@pytest.mark.parametrize(
    "args, said",
    [
        (["--trials", "2"], "--resume needs --report DIR: the sweep's journal is DIR/trials.jsonl"),
        (["--trials", "2", "--trial", "1", "--report", "R"], "--trial K runs one trial of each"),
        (["--report", "R"], "--resume finishes an interrupted sweep (--trials, --vary, "),
        (["--faults", "all", "--report", "R"], "not one trial, --faults all or --commissioning"),
        (["--commissioning", "--report", "R"], "not one trial, --faults all or --commissioning"),
    ],
)
def test_resume_outside_a_sweep_with_a_report_is_a_usage_error(tree, tmp_path, run_cli, args, said):
    args = [tmp_path / "R" if a == "R" else a for a in args]
    result = run_cli("verify", tree, *args, "--resume", catch_exceptions=True)
    assert exit_code_of(result) == 2
    (line,) = result.stderr.splitlines()
    assert said in line and result.stdout == ""
    assert not (tmp_path / "R").exists()


def test_ctrl_c_right_after_a_trial_is_journaled_counts_it(tree, tmp_path, run_cli, monkeypatch):
    # Ctrl-C that arrives just after a trial's line is written (the moment someone watching the
    # journal reacts to) must not make the message count one trial fewer than the journal holds:
    # the journal's line and the count go together.
    from verifier.experiments.journal import Journal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    written = Journal.append

    def then_ctrl_c(journal, result):
        written(journal, result)
        if result.trial == 1:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(Journal, "append", then_ctrl_c)
    report = tmp_path / "study"
    try:
        result = run_cli(
            "verify",
            tree,
            "--trials",
            "4",
            "--seed",
            "8",
            "--jobs",
            "1",
            "--report",
            report,
            catch_exceptions=True,
        )
    finally:
        signal.signal(signal.SIGINT, previous)
    assert exit_code_of(result) == 128 + signal.SIGINT
    done = len(journal_lines(report)) - 1
    assert done == 2
    assert result.stderr.splitlines()[-1].startswith(
        f"krlgen verify: interrupted after {done} of 4 trials;"
    )


@pytest.mark.slow
def test_a_study_interrupted_by_ctrl_c_is_finished_by_resume(tree, tmp_path, run_cli, monkeypatch):
    report = tmp_path / "study"
    study = [tree, "--trials", "16", "--seed", "8", "--json"]
    # Held once 3 trials are journaled (tests/support/held.py), so the Ctrl-C cannot come after
    # the sweep has finished, however fast the trials run.
    command = ["verify", *study, "--jobs", "2", "--report", report]
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    with HeldCommand("journaled:3", *command, **pipes) as held:
        held.wait_held()
        os.killpg(held.pid, signal.SIGINT)  # the process group: the command, its workers
        stdout, stderr = held.process.communicate(timeout=30)
    process, journal = held.process, report / "trials.jsonl"
    assert process.returncode == 128 + signal.SIGINT, stderr
    done = len(journal_lines(report)) - 1
    assert done == 3
    assert stderr.splitlines()[-1] == (
        f"krlgen verify: interrupted after 3 of 16 trials; they are in {journal}: the same "
        f"command with --resume runs the other {16 - done}"
    )
    assert stdout == "" and "Traceback" not in stderr
    before = {(r["condition"], r["trial"]) for r in journal_lines(report)[1:]}

    ran = counted_trials(monkeypatch)
    resumed = run_cli(*["verify", *study, "--jobs", "1", "--report", report, "--resume"])
    assert exit_code_of(resumed) == 0, resumed.output
    assert f"resumed: {done} of 16 trials already done" in resumed.stderr
    assert len(ran) == 16 - done and not before & set(ran)  # none of the finished ones again
    assert len(journal_lines(report)) == 1 + 16
    monkeypatch.undo()  # the counting run_trial cannot go to worker processes

    whole = run_cli("verify", *study, "--jobs", "2", "--report", tmp_path / "whole")
    assert exit_code_of(whole) == 0, whole.output
    assert json.loads(resumed.stdout) == json.loads(whole.stdout)
    assert resumed.stdout == whole.stdout
    for name in ("trials.json", "trials.csv"):
        assert (report / name).read_text() == (tmp_path / "whole" / name).read_text()
