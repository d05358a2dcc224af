"""A sweep's worker processes and temporary folders go with it, however it is ended (issue 14).

`kill -TERM` or `kill -KILL` of `krlgen verify --trials 20 --jobs 2` left both workers running;
Ctrl-C was clean. Each case starts the real command, waits until its two workers run, signals it
and looks at what is left.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support.cli import KRLGEN, built_sample

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def children(pid: int) -> set[int]:
    """The processes whose parent is `pid`."""
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        # pid (comm) state ppid ...: comm may hold spaces, so split after its parenthesis
        if int(stat.rpartition(")")[2].split()[1]) == pid:
            found.add(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rpartition(")")[2].split()[0] != "Z"  # a zombie has ended


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("signals"))


def start_sweep(tree: Path, tmp: Path, *extra: str) -> tuple[subprocess.Popen, set[int]]:
    """The sweep as a process, with its two workers running; TMPDIR is `tmp`."""
    env = {**os.environ, "TMPDIR": str(tmp)}
    args = [str(KRLGEN), "verify", str(tree), "--trials", "40", "--jobs", "2", *extra]
    process = subprocess.Popen(
        args,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        # As in a terminal: Ctrl-C reaches the process group, the command and its workers.
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    workers: set[int] = set()
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = children(process.pid)
    assert len(workers) >= 2, "the sweep did not start its workers"
    time.sleep(1.0)  # into the trials
    return process, workers


@pytest.mark.slow
@pytest.mark.parametrize("how", ["TERM", "KILL", "INT to the group"])
def test_the_workers_die_with_the_sweep(tree, tmp_path, how):
    process, workers = start_sweep(tree, tmp_path, "--vary", "skill.recheck_empty_scan=false")
    if how == "INT to the group":
        os.killpg(process.pid, signal.SIGINT)
    else:
        os.kill(process.pid, getattr(signal, f"SIG{how}"))
    code = process.wait(timeout=30)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(alive(w) for w in workers):
        time.sleep(0.1)
    assert not any(alive(w) for w in workers), f"workers still running after SIG{how}"
    if how == "TERM":
        assert code == 128 + signal.SIGTERM
    if how != "KILL":  # a killed process cannot clean up; the kernel still ends its workers
        assert not list(tmp_path.glob("krlgen-sweep-*")), "the rebuilt programs' folder stayed"


@pytest.mark.slow
def test_sigterm_ends_a_sweep_in_one_process_as_cleanly(tree, tmp_path):
    # With --jobs 1 the trials run in the command's own process: SIGTERM killed it outright,
    # exit -15, and the folder of the rebuilt programs stayed in TMPDIR.
    process = subprocess.Popen(
        [str(KRLGEN), "verify", str(tree), "--trials", "40", "--jobs", "1"]
        + ["--vary", "skill.recheck_empty_scan=false"],
        env={**os.environ, "TMPDIR": str(tmp_path)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(tmp_path.glob("krlgen-sweep-*/condition0")):
        time.sleep(0.1)
    assert list(tmp_path.glob("krlgen-sweep-*")), "the sweep did not rebuild its program"
    time.sleep(1.0)  # into the trials
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=30) == 128 + signal.SIGTERM
    assert not list(tmp_path.glob("krlgen-sweep-*")), "the rebuilt programs' folder stayed"
