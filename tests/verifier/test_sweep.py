"""Monte Carlo sweeps: seeded trials per condition, Wilson intervals, replay, crashes."""

from __future__ import annotations

import json

import pytest

from krlgen.model.cell import load_cell
from krlgen.model.diagnostics import InputError
from support import SAMPLES
from verifier.experiments.sweep import (
    TrialResult,
    cell_with,
    conditions_of,
    parse_vary,
    programs_for,
    sweep,
    trial_seed,
    wilson,
    worker_count,
)

CELL = load_cell(SAMPLES / "cell.yaml")
CELL_FOLDER = SAMPLES  # for sweeps whose trials are faked: never read


@pytest.mark.parametrize(
    "k, n, low, high",
    [
        (0, 10, 0.0, 0.2775),
        (10, 10, 0.7225, 1.0),
        (5, 10, 0.2366, 0.7634),
        (98, 100, 0.9300, 0.9945),
    ],
)
def test_wilson_interval_matches_known_values(k, n, low, high):
    assert wilson(k, n) == pytest.approx((low, high), abs=5e-4)


def test_trial_seeds_depend_on_sweep_condition_and_trial():
    seeds = {trial_seed(s, c, k) for s in (0, 1) for c in (0, 1) for k in (0, 1)}
    assert len(seeds) == 8 and trial_seed(3, 1, 4) == trial_seed(3, 1, 4)


def test_vary_sets_keys_with_units_and_validates_them():
    ((key, values),) = parse_vary(("skill.v_scan=0.4 m/s,200 mm/s",))
    assert [cell_with(CELL, {key: v}).skill.v_scan for v in values] == pytest.approx([0.4, 0.2])
    with pytest.raises(InputError, match="more than the KR 15 moves on a path"):
        cell_with(CELL, {"skill.v_scan": 3.0})


@pytest.mark.parametrize(
    "text, column, fragment",
    [
        ("skill.v_scan=[0.2", 14, "the value '[0.2' cannot be read (expected ',' or ']'"),
        ("skill.v_scan=0.2,*x", 18, "the value '*x' cannot be read (found undefined alias 'x')"),
        ("skill.v_scan=0.2,", 18, "'' is not one value"),
        ("skill.v_scan={a: 1}", 14, "'{a: 1}' is not one value"),
        ("={a: [}", 1, "'={a: [}' is not KEY=V1,V2,..."),
        ("=*x", 1, "'=*x' is not KEY=V1,V2,..."),
    ],
)
def test_a_vary_that_is_no_yaml_value_is_refused_with_its_column(text, column, fragment):
    # Raw PyYAML errors before (issue 14).
    with pytest.raises(InputError) as caught:
        parse_vary((text,))
    (finding,) = caught.value.findings
    assert (finding.file, finding.line, finding.col) == ("--vary", 1, column)
    assert fragment in finding.message


def test_a_vary_value_beyond_every_float_is_refused():
    ((key, values),) = parse_vary(("skill.v_scan=0.2," + "1" * 400,))
    with pytest.raises(InputError, match="expects a finite velocity, got a number of 400 digits"):
        cell_with(CELL, {key: values[1]})


def test_a_table_names_a_key_with_one_value_once_below_it():
    conditions = conditions_of(
        CELL, parse_vary(("skill.v_scan=0.2,0.4", "skill.recheck_empty_scan=false"))
    )
    from verifier.experiments.sweep import table

    lines = table(conditions, 0).splitlines()
    assert lines[1].startswith("skill.v_scan=0.2 ") and lines[2].startswith("skill.v_scan=0.4 ")
    assert lines[-2] == "every condition: skill.recheck_empty_scan=False"


def test_several_vary_options_make_a_grid_in_order():
    conditions = conditions_of(CELL, parse_vary(("skill.v_scan=0.2,0.4", "skill.v_feed=0.05,0.1")))
    assert [c.vary for c in conditions] == [
        {"skill.v_scan": 0.2, "skill.v_feed": 0.05},
        {"skill.v_scan": 0.2, "skill.v_feed": 0.1},
        {"skill.v_scan": 0.4, "skill.v_feed": 0.05},
        {"skill.v_scan": 0.4, "skill.v_feed": 0.1},
    ]


@pytest.fixture
def built(tmp_path, run_cli):
    out = tmp_path / "KRC"
    assert run_cli("build", SAMPLES / "cell.yaml", "-o", out).exit_code == 0
    return out


def test_results_are_the_same_for_one_and_two_jobs(built, run_cli):
    args = [
        "verify",
        built,
        "--trials",
        "3",
        "--vary",
        "skill.v_scan=0.2,0.5",
        "--seed",
        "7",
        "--json",
    ]
    one = json.loads(run_cli(*args, "--jobs", "1").stdout)
    two = json.loads(run_cli(*args, "--jobs", "2").stdout)
    assert one == two
    assert one["seed"] == 7 and one["trials"] == 3 and len(one["conditions"]) == 2
    assert sum(one["conditions"][0]["counts"].values()) == 3


def test_a_replayed_trial_equals_its_result_in_the_sweep(built):
    folder = built / "R1" / "Program"
    whole = sweep(conditions_of(CELL, []), folder, trials=3, seed=11, jobs=1)[0].results
    alone = sweep(conditions_of(CELL, []), folder, trials=3, seed=11, jobs=1, only_trial=2)[
        0
    ].results
    assert alone == [whole[2]]


def test_a_crashing_trial_is_reported_with_its_seed_and_the_sweep_goes_on(built, tmp_path):
    conditions = conditions_of(CELL, parse_vary(("skill.v_scan=0.2,0.3",)))
    conditions[1].folder = tmp_path / "gone"  # its program cannot be loaded: every trial crashes
    sweep(conditions, built / "R1" / "Program", trials=1, seed=0, jobs=1)
    ok, crashed = (c.summary() for c in conditions)
    assert sum(ok["counts"].values()) == 1 and not ok["crashed"]
    assert crashed["crashed"][0]["seed"] == trial_seed(0, 1, 0)
    assert "FileNotFoundError" in crashed["crashed"][0]["error"]


def test_report_holds_every_trial(built, run_cli, tmp_path):
    result = run_cli("verify", built, "--trials", "2", "--jobs", "1", "--report", tmp_path / "r")
    assert result.exit_code == 0, result.output  # no trial crashed or failed silently
    rows = json.loads((tmp_path / "r" / "trials.json").read_text())
    assert [r["trial"] for r in rows] == [0, 1]
    assert (tmp_path / "r" / "trials.csv").read_text().count("\n") == 3


def test_sweep_report_draws_the_outcome_bars_and_error_histograms(built, run_cli, tmp_path):
    import matplotlib.image

    result = run_cli(
        "verify",
        built,
        "--trials",
        "2",
        "--vary",
        "skill.v_scan=0.2,0.3",
        "--jobs",
        "2",
        "--report",
        tmp_path / "r",
    )
    assert result.exit_code == 0, result.output
    for name in ("outcomes.png", "errors.png"):
        image = matplotlib.image.imread(tmp_path / "r" / name)
        assert image.shape[0] > 300 and image.shape[1] > 400
        assert len({tuple(p) for p in image.reshape(-1, image.shape[2])[::97]}) > 10


def test_a_varied_key_that_changes_the_program_runs_a_rebuilt_program(built, run_cli):
    result = run_cli(
        "verify",
        built,
        "--trials",
        "1",
        "--vary",
        "skill.latency_compensation=false,true",
        "--vary",
        "skill.v_scan=0.2",
        "--jobs",
        "1",
        "--json",
    )
    plain, compensated = json.loads(result.stdout)["conditions"]
    assert (
        "skill.latency_compensation=True, skill.v_scan=0.2 changes the generated program"
        in result.stderr
    )
    assert "latency_compensation=False changes" not in result.stderr
    # The compensated program moves the measured middle back against the scan (by v times the
    # nominal 22 ms, more than the model's latency: it over-corrects, docs/experiments.md).
    shift = compensated["grasp_error_mm"]["eta"]["mean"] - plain["grasp_error_mm"]["eta"]["mean"]
    assert shift < -1.0


class _FirstSwitch:
    """A recorder for verify.trial that keeps the physical cell's barrier switchings."""

    def attach(self, controller, sim) -> None:
        self.sim = sim

    def finish(self, controller, sim) -> None:
        self.switches = list(sim.switches)


def test_trials_meet_the_12_ms_tick_at_every_phase(built):
    # The phase of B1's edge against the controller's tick is not drawn separately: the cable's
    # place (fixture tolerance +/-10 mm, far more than v_S x 12 ms) and B1's pulse phase and noise
    # draw it. This holds that: over a few seeds, the first edges fall into every third of a tick.
    from verifier.trial.verify import locate, trial

    cell, folder, _ = locate(built, None)
    thirds = set()
    for seed in range(9):
        recorder = _FirstSwitch()
        trial(cell, folder, trial_seed(5, 0, seed), until_s=1.6, recorder=recorder)
        first = next(t for barrier, t, _ in recorder.switches if barrier == "B1")
        thirds.add(int((first % 0.012) / 0.004))
    assert thirds == {0, 1, 2}


def test_the_remission_varies_from_trial_to_trial():
    from verifier.cell.physical_cell import CellSim
    from verifier.trial.verify import sim_parameters

    seen = set()
    for seed in (1, 2):
        with CellSim(CELL, seed, with_cable=False, **sim_parameters(CELL)) as sim:
            seen.add(round(sim.sight.remission, 6))
    nominal = CELL.simulation.b1.remission_black_tape
    assert len(seen) == 2 and all(0.8 * nominal < r < 1.2 * nominal for r in seen)


def test_a_sweep_starts_no_more_workers_than_trials_or_cores(monkeypatch):
    # `--jobs 100 --trials 4` forked 100 workers, 4 GB (issue 14).
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    assert worker_count(100, 4) == 2
    assert worker_count(100, 1) == 1
    assert worker_count(1, 400) == 1
    monkeypatch.setattr("os.cpu_count", lambda: 16)
    assert worker_count(100, 4) == 4
    assert worker_count(8, 400) == 8


def _fake_trial(job: tuple) -> TrialResult:
    """A trial that runs nothing: its outcome is S, its cycle time its trial number."""
    _, _, condition, k, seed, *_ = job
    return TrialResult(condition, k, seed, "S", 1, True, False, float(k))


def test_finished_trials_are_not_run_again_and_take_their_place_in_order(monkeypatch):
    ran = []
    monkeypatch.setattr(
        "verifier.experiments.sweep.run_trial", lambda job: ran.append(job[2:4]) or _fake_trial(job)
    )
    conditions = conditions_of(CELL, parse_vary(("skill.v_scan=0.2,0.3",)))
    before = [
        TrialResult(1, 2, trial_seed(4, 1, 2), "U"),
        TrialResult(0, 0, trial_seed(4, 0, 0), "f"),
    ]
    arrived = []
    sweep(conditions, CELL_FOLDER, 3, 4, jobs=1, finished=before, arrived=arrived.append)
    assert ran == [(0, 1), (0, 2), (1, 0), (1, 1)]
    assert [(r.condition, r.trial) for r in arrived] == ran  # the new ones only
    assert [r.outcome for r in conditions[0].results] == ["f", "S", "S"]
    assert [(r.trial, r.outcome) for r in conditions[1].results] == [(0, "S"), (1, "S"), (2, "U")]


def test_only_conditions_that_vary_a_key_are_rendered_to_find_a_changed_program(
    tmp_path, monkeypatch
):
    # A sweep without --vary runs the tree as it is; loading the templates to find that out
    # cost each such sweep ~0.1 s before it started.
    from krlgen.generate import render

    rendered = []
    real = render.render_skill

    def counted(cell, name):
        rendered.append(cell)
        return real(cell, name)

    monkeypatch.setattr(render, "render_skill", counted)
    assert programs_for(conditions_of(CELL, []), CELL, tmp_path) == []
    assert rendered == []
    varied = conditions_of(CELL, parse_vary(["skill.delta_s_max=13,15"]))
    notes = programs_for(varied, CELL, tmp_path)
    assert len(rendered) == 3  # the tree's cell once, and each condition
    assert [c.folder is not None for c in varied] == [True, False] and len(notes) == 1
