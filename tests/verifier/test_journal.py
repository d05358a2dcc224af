"""The journal of a study (DIR/trials.jsonl): every finished trial as one line, given back whole
on resume; a line cut short is dropped, and a journal of another study is refused with what
differs, never mixed with this one (issue 16)."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from krlgen import __version__
from verifier.experiments.journal import JournalError, Study, model_digest, resume, start
from verifier.experiments.sweep import TrialResult, trial_seed

STUDY = Study(
    seed=4,
    vary=[["skill.v_scan", [0.2, 0.3]]],
    trials=3,
    trial=None,
    faults=[],
    model_uncertainty=False,
    coverage=False,
    operation={},
    cell="c" * 64,
    programs="p" * 64,
)


def result(condition: int, trial: int, **fields) -> TrialResult:
    """A finished trial of STUDY, with its own seed."""
    fields = {"outcome": "S", "program_result": 1, "agrees": True, "cycle_time_s": 2.5, **fields}
    return TrialResult(condition, trial, trial_seed(STUDY.seed, condition, trial), **fields)


def journal_of(path, results: list[TrialResult], study: Study = STUDY):
    with start(path, study) as journal:
        for r in results:
            journal.append(r)
    return path


def test_every_result_comes_back_as_it_went_in(tmp_path):
    results = [
        result(1, 2, grasp_error_mm={"eta": 3.0000000000000004, "xi": -1.25}),
        result(0, 0, lines_run={"PICK_DLO.src": {12: 1, 301: 4}}, model={"simulation.x": 0.1}),
        result(0, 1, outcome=None, program_result=None, crash="ValueError: no (run.py:3)"),
    ]
    resumed = resume(journal_of(tmp_path / "trials.jsonl", results), STUDY)
    resumed.journal.close()
    assert resumed.found and not resumed.cut_short
    assert resumed.finished == results  # in the order they finished, floats to the last bit


def test_a_last_line_cut_short_is_dropped_and_its_trial_runs_again(tmp_path):
    path = journal_of(tmp_path / "trials.jsonl", [result(0, 0), result(0, 1)])
    whole = path.read_bytes()
    line = json.dumps({"condition": 0, "trial": 2, "seed": 1}).encode()
    path.write_bytes(whole + line[:20])  # killed while writing trial 2
    resumed = resume(path, STUDY)
    assert resumed.cut_short
    assert [(r.condition, r.trial) for r in resumed.finished] == [(0, 0), (0, 1)]
    resumed.journal.append(result(0, 2))
    resumed.journal.close()
    again = resume(path, STUDY)
    again.journal.close()
    assert [r.trial for r in again.finished] == [0, 1, 2] and not again.cut_short


@pytest.mark.parametrize(
    "change, said",
    [
        ({"seed": 5}, "--seed: 4 there, 5 here"),
        (
            {"vary": [["skill.v_scan", [0.2, 0.4]]]},
            "--vary: skill.v_scan=0.2,0.3 there, skill.v_scan=0.2,0.4 here",
        ),
        ({"vary": []}, "--vary: skill.v_scan=0.2,0.3 there, none here"),
        ({"trials": 40}, "--trials: 3 there, 40 here"),
        ({"trial": 2}, "--trial: not given there, 2 here"),
        ({"faults": ["b1_dead", "no_cable"]}, "--fault: none there, b1_dead,no_cable here"),
        ({"model_uncertainty": True}, "--model-uncertainty: not given there, given here"),
        ({"coverage": True}, "--coverage: not given there, given here"),
        (
            {"operation": {"operation.mode": "T1"}},
            "--mode/--override/--stop: none there, operation.mode=T1 here",
        ),
        ({"cell": "d" * 64}, "the cell is not the one it ran"),
        ({"programs": "q" * 64}, "the program is not the one it ran (built again or edited since)"),
        ({"krlgen": "9.9"}, f"it was written by krlgen {__version__}, this is krlgen 9.9"),
        ({"model": "m" * 64}, "krlgen's model of the cell is not the one it ran (its code changed"),
    ],
)
def test_a_journal_of_another_study_is_refused_naming_what_differs(tmp_path, change, said):
    path = journal_of(tmp_path / "trials.jsonl", [result(0, 0)])
    with pytest.raises(JournalError) as refused:
        resume(path, replace(STUDY, **change))
    message = str(refused.value)
    assert message.startswith(f"--resume: {path} is the journal of another study: {said}")
    assert message.endswith("; run without --resume to start the study over")
    assert "\n" not in message
    assert path.read_bytes().count(b"\n") == 2  # left as it was


def test_every_difference_is_named(tmp_path):
    path = journal_of(tmp_path / "trials.jsonl", [])
    with pytest.raises(JournalError, match="--seed: 4 there, 1 here; --trials: 3 there, 8 here;"):
        resume(path, replace(STUDY, seed=1, trials=8))


@pytest.mark.parametrize(
    "line, said",
    [
        ({"seed": 12345}, "trial 1 of condition 0 has the seed 12345, not "),
        ({"trial": 3}, "trial 3 of condition 0 is not one of this study's"),
        ({"condition": 2}, "trial 1 of condition 2 is not one of this study's"),
        ({"outcome": "S", "extra": 1}, "not a trial's result: the journal is damaged"),
    ],
)
def test_a_result_that_is_not_this_studys_is_refused_at_its_line(tmp_path, line, said):
    from dataclasses import asdict

    path = journal_of(tmp_path / "trials.jsonl", [result(0, 0)])
    row = {**asdict(result(0, 1)), **line}
    if "seed" not in line:
        row["seed"] = trial_seed(STUDY.seed, row["condition"], row["trial"])
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
    with pytest.raises(JournalError) as refused:
        resume(path, STUDY)
    assert str(refused.value).startswith(f"--resume: {path}:3: ")
    assert said in str(refused.value)


def test_a_damaged_line_before_the_last_is_refused_not_dropped(tmp_path):
    from dataclasses import asdict

    path = journal_of(tmp_path / "trials.jsonl", [result(0, 0)])
    with open(path, "ab") as f:
        f.write(b'{"condition": 0, "tri\n' + json.dumps(asdict(result(0, 2))).encode() + b"\n")
    with pytest.raises(JournalError, match=r":3: not a trial's result: the journal is damaged"):
        resume(path, STUDY)


def test_a_trial_written_twice_is_refused(tmp_path):
    path = journal_of(tmp_path / "trials.jsonl", [result(0, 1), result(1, 0), result(0, 1)])
    with pytest.raises(JournalError, match=r":4: trial 1 of condition 0 is in it twice \(line 2"):
        resume(path, STUDY)


def test_a_file_that_is_no_journal_is_refused(tmp_path):
    path = tmp_path / "trials.jsonl"
    path.write_text('{"trial": 0}\n')
    with pytest.raises(JournalError, match=r"trials.jsonl:1: not the journal of a krlgen study"):
        resume(path, STUDY)
    assert path.read_text() == '{"trial": 0}\n'


@pytest.mark.parametrize("there", ["no file", "an empty file", "a header cut short"])
def test_without_even_a_whole_header_a_new_journal_is_started(tmp_path, there):
    path = tmp_path / "trials.jsonl"
    if there == "an empty file":
        path.write_bytes(b"")
    elif there == "a header cut short":
        path.write_bytes(json.dumps(STUDY.header()).encode()[:30])
    resumed = resume(path, STUDY)
    resumed.journal.close()
    assert not resumed.found and resumed.finished == []
    assert json.loads(path.read_text()) == STUDY.header()


def test_starting_replaces_the_journal_there(tmp_path):
    path = journal_of(tmp_path / "trials.jsonl", [result(0, 0), result(0, 1)])
    journal_of(path, [result(1, 1)])
    resumed = resume(path, STUDY)
    resumed.journal.close()
    assert [(r.condition, r.trial) for r in resumed.finished] == [(1, 1)]


def test_header_holds_what_defines_the_study(tmp_path):
    path = journal_of(tmp_path / "trials.jsonl", [])
    header = json.loads(path.read_text())
    assert header == {
        "journal": "krlgen study journal 1",
        "seed": 4,
        "vary": [["skill.v_scan", [0.2, 0.3]]],
        "trials": 3,
        "trial": None,
        "faults": [],
        "model_uncertainty": False,
        "coverage": False,
        "operation": {},
        "cell": "c" * 64,
        "programs": "p" * 64,
        "krlgen": __version__,
        "model": model_digest(),
    }


def test_the_models_digest_is_of_the_verifiers_code(tmp_path):
    # Same code, same digest (a resumed study in another process agrees); a journal written
    # before this field existed, as one of an older model, is refused, not resumed.
    assert model_digest() == model_digest.__wrapped__()
    path = tmp_path / "trials.jsonl"
    header = {k: v for k, v in STUDY.header().items() if k != "model"}
    path.write_text(json.dumps(header) + "\n")
    with pytest.raises(JournalError, match="krlgen's model of the cell is not the one it ran"):
        resume(path, STUDY)
