"""Sweeps on a dask.distributed cluster (`--scheduler`, issue 16): a real local cluster of two
worker processes gives the same trials, one by one, as local processes with the same seed, also
when one of its workers is killed while it runs a trial; an address where no scheduler answers
is one line naming the option, exit 2.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support import ROOT, SAMPLES
from support.cli import built_sample, exit_code_of

distributed = pytest.importorskip("distributed")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes, one thread each, and the scheduler, for the whole module."""
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # any free port: a cluster of the developer's may hold 8787
        silence_logs=logging.ERROR,
    ) as running:
        yield running


@pytest.fixture(scope="module")
def client(cluster):
    """The test's own view of the cluster: which worker runs what, and their processes."""
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as watching:
        yield watching


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("cluster"))


def trials_of(run_cli, tmp_path: Path, name: str, *args: object) -> tuple[dict, list]:
    """`krlgen verify ARGS --json --report DIR`: its JSON and the rows of trials.json."""
    report = tmp_path / name
    result = run_cli("verify", *args, "--json", "--report", report, catch_exceptions=True)
    assert exit_code_of(result) == 0, result.output
    return json.loads(result.stdout), json.loads((report / "trials.json").read_text())


def test_a_sweep_on_a_cluster_gives_the_local_trials_one_by_one(tree, cluster, run_cli, tmp_path):
    sweep = [tree, "--trials", "6", "--seed", "3"]
    here = trials_of(run_cli, tmp_path, "here", *sweep, "--jobs", "1")
    there = trials_of(run_cli, tmp_path, "there", *sweep, "--scheduler", cluster.scheduler_address)
    assert there == here
    assert [row["trial"] for row in there[1]] == list(range(6))


def test_a_condition_with_a_rebuilt_program_sends_that_program(tree, cluster, run_cli, tmp_path):
    # The compensated condition runs a program rebuilt in a temporary folder of this machine,
    # which a worker elsewhere could not read: it gets the files themselves.
    sweep = [
        tree,
        "--trials",
        "2",
        "--seed",
        "4",
        "--vary",
        "skill.latency_compensation=false,true",
    ]
    here = trials_of(run_cli, tmp_path, "here", *sweep, "--jobs", "2")
    there = trials_of(run_cli, tmp_path, "there", *sweep, "--scheduler", cluster.scheduler_address)
    assert there == here
    assert [(row["condition"], row["trial"]) for row in there[1]] == [
        (0, 0),
        (0, 1),
        (1, 0),
        (1, 1),
    ]
    plain, compensated = there[0]["conditions"]
    assert plain["grasp_error_mm"] != compensated["grasp_error_mm"]


def test_the_trials_of_a_killed_worker_run_on_another_with_the_same_results(
    tree, cluster, client, run_cli, tmp_path
):
    sweep = [tree, "--trials", "16", "--seed", "5"]
    process = subprocess.Popen(
        [sys.executable, "-m", "krlgen.cli", "verify", *map(str, sweep), "--json"]
        + ["--report", str(tmp_path / "there"), "--scheduler", cluster.scheduler_address],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        victim = busy_worker_once_trials_finished(client, finished=2)
        running = set(client.processing(workers=[victim])[victim])
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 0, stderr
    assert pid not in client.run(os.getpid).values(), "the worker was not killed"

    def taken_back(dask_scheduler) -> list:
        # A trial the dead worker had is scheduled again: processing -> released -> ...
        log = dask_scheduler.transition_log
        return [t[0] for t in log if t[0] in running and t[1:3] == ("processing", "released")]

    assert client.run_on_scheduler(taken_back), "no trial was running on the killed worker"
    here = trials_of(run_cli, tmp_path, "here", *sweep, "--jobs", "2")
    there = json.loads(stdout), json.loads((tmp_path / "there" / "trials.json").read_text())
    assert there == here


def busy_worker_once_trials_finished(client, finished: int) -> str:
    """The address of a worker running a trial of the sweep, once `finished` of its trials are
    done (so the sweep is under way and the worker is in the middle of one)."""

    def progress(dask_scheduler) -> tuple[int, list]:
        trials = [t for t in dask_scheduler.tasks.values() if str(t.key).startswith("krlgen-")]
        done = sum(t.state == "memory" for t in trials)
        running = {t.processing_on.address for t in trials if t.processing_on is not None}
        return done, sorted(running)

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done, running = client.run_on_scheduler(progress)
        if done >= finished and running:
            return running[0]
        time.sleep(0.05)
    raise AssertionError("the sweep did not get under way on the cluster")


def test_sigterm_cancels_the_trials_on_the_cluster(tree, cluster, client):
    process = subprocess.Popen(
        [sys.executable, "-m", "krlgen.cli", "verify", str(tree), "--trials", "40"]
        + ["--scheduler", cluster.scheduler_address],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        busy_worker_once_trials_finished(client, finished=1)
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=30)
    finally:
        process.kill()
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert "Traceback" not in stderr

    def trials_left(dask_scheduler) -> int:
        return sum(str(key).startswith("krlgen-") for key in dask_scheduler.tasks)

    deadline = time.monotonic() + 10
    while client.run_on_scheduler(trials_left) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not client.run_on_scheduler(trials_left), "trials of the ended sweep still queued"


def test_tune_runs_its_trials_on_the_cluster(cluster, run_cli):
    tune = ["tune", SAMPLES / "cell.yaml", "--target", "0.5", "--trials", "4", "--highest", "0.25"]
    here = run_cli(*tune, "--jobs", "1", "--json", catch_exceptions=True)
    there = run_cli(
        *tune, "--scheduler", cluster.scheduler_address, "--json", catch_exceptions=True
    )
    assert exit_code_of(there) == exit_code_of(here)
    assert json.loads(there.stdout) == json.loads(here.stdout)


def test_every_fault_on_the_cluster_is_judged_as_here(tree, cluster, run_cli):
    faults = ["verify", tree, "--faults", "all", "--seed", "2", "--json"]
    here = run_cli(*faults, catch_exceptions=True)
    there = run_cli(*faults, "--scheduler", cluster.scheduler_address, catch_exceptions=True)
    assert exit_code_of(there) == exit_code_of(here)
    assert json.loads(there.stdout) == json.loads(here.stdout)


def test_a_falsifier_on_the_cluster_searches_as_here(tree, cluster, run_cli, tmp_path):
    search = ["falsify", tree, "--budget", "3", "--seed", "4", "--json"]
    here = run_cli(*search, "--jobs", "1", "--report", tmp_path / "here")
    there = run_cli(
        *search, "--scheduler", cluster.scheduler_address, "--report", tmp_path / "there"
    )
    assert exit_code_of(here) == exit_code_of(there) == 0, there.output
    assert json.loads(there.stdout) == json.loads(here.stdout)
    journal = [
        (tmp_path / name / "falsify.jsonl").read_text().splitlines()[1:]
        for name in ("here", "there")
    ]
    assert sorted(journal[0]) == sorted(journal[1])  # the same trials, in the order they finished


def test_an_address_where_no_scheduler_answers_is_one_line_and_exit_2(tree, run_cli):
    result = run_cli(
        "verify", tree, "--trials", "2", "--scheduler", "tcp://127.0.0.1:1", catch_exceptions=True
    )
    assert exit_code_of(result) == 2
    (line,) = result.stderr.splitlines()
    # The network's own reason, at once: no client waited for a scheduler that is not there.
    assert line == "krlgen verify: --scheduler: cannot reach tcp://127.0.0.1:1: Connection refused"
    assert result.stdout == ""


def test_the_environment_names_the_scheduler_unless_jobs_is_given(tree, run_cli, monkeypatch):
    monkeypatch.setenv("KRLGEN_SCHEDULER", "tcp://127.0.0.1:1")
    result = run_cli("verify", tree, "--trials", "1", catch_exceptions=True)
    assert exit_code_of(result) == 2
    assert "--scheduler: cannot reach tcp://127.0.0.1:1" in result.stderr
    local = run_cli("verify", tree, "--trials", "1", "--jobs", "1", catch_exceptions=True)
    assert exit_code_of(local) == 0, local.output


def test_jobs_and_scheduler_together_are_a_usage_error(tree, run_cli):
    result = run_cli(
        "verify", tree, "--trials", "1", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"
    )
    assert result.exit_code == 2
    assert "--jobs runs the trials in local processes, --scheduler on a cluster" in result.stderr


def test_a_sweep_without_scheduler_does_not_import_distributed(tree):
    # Its import costs a plain command nothing (issue 16).
    code = (
        "import sys; from support.cli import invoke; "
        f"r = invoke('verify', {str(tree)!r}, '--trials', '1', '--jobs', '1'); "
        "print(r.exit_code, 'distributed' in sys.modules)"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["0", "False"], out.stderr


def test_a_study_on_the_cluster_is_journaled_and_resumed_there(tree, cluster, run_cli, tmp_path):
    # The results come back from the workers in any order; the command's process journals
    # them as they come, and a resumed study on the cluster runs the missing ones only.
    sweep = [tree, "--trials", "6", "--seed", "9"]
    here = trials_of(run_cli, tmp_path, "here", *sweep, "--jobs", "1")
    address = ["--scheduler", cluster.scheduler_address]
    there = trials_of(run_cli, tmp_path, "there", *sweep, *address)
    journal = (tmp_path / "there" / "trials.jsonl").read_bytes().split(b"\n")
    assert sorted(json.loads(line)["trial"] for line in journal[1:-1]) == list(range(6))
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "trials.jsonl").write_bytes(b"\n".join(journal[:3]) + b"\n")
    result = run_cli("verify", *sweep, *address, "--json", "--report", tmp_path / "cut", "--resume")
    assert exit_code_of(result) == 0, result.output
    assert "resumed: 2 of 6 trials already done" in result.stderr
    rows = [
        json.loads(line) for line in (tmp_path / "cut" / "trials.jsonl").read_text().splitlines()
    ]
    assert sorted(row["trial"] for row in rows[1:]) == list(range(6))  # the 4 missing ones ran
    resumed = json.loads(result.stdout), json.loads((tmp_path / "cut" / "trials.json").read_text())
    assert resumed == there == here
