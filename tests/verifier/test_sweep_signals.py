"""A sweep's worker processes and temporary folders go with it, however it is ended (issue 14).

`kill -TERM` or `kill -KILL` of `krlgen verify --trials 20 --jobs 2` left both workers running;
Ctrl-C was clean. Each case starts the real command, held in the middle of its trials
(tests/support/held.py: each worker at 0.5 s of a trial's simulated time), signals it and looks at
what is left. Held, the sweep cannot have ended before the signal, however fast its trials run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support.cli import HeldCommand, built_sample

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


def start_sweep(tree: Path, tmp: Path, *extra: str) -> tuple[HeldCommand, set[int]]:
    """The sweep as a process, its two workers held in their first trials; TMPDIR is `tmp`."""
    env = {**os.environ, "TMPDIR": str(tmp)}
    args = ["verify", str(tree), "--trials", "40", "--jobs", "2", *extra]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    # As in a terminal: Ctrl-C reaches the process group, the command and its workers.
    held = HeldCommand("sim:0.5", *args, env=env, **quiet)
    workers = set(held.wait_held(count=2))
    assert workers <= children(held.pid), "the held trials do not run in the sweep's workers"
    return held, workers


@pytest.mark.slow
@pytest.mark.parametrize("how", ["TERM", "KILL", "INT to the group"])
def test_the_workers_die_with_the_sweep(tree, tmp_path, how):
    held, workers = start_sweep(tree, tmp_path, "--vary", "skill.recheck_empty_scan=false")
    with held:
        if how == "INT to the group":
            os.killpg(held.pid, signal.SIGINT)
        else:
            os.kill(held.pid, getattr(signal, f"SIG{how}"))
        code = held.process.wait(timeout=30)
        deadline = time.monotonic() + 30  # the kernel's and the pool's time to end them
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
    args = ["verify", str(tree), "--trials", "40", "--jobs", "1"]
    args += ["--vary", "skill.recheck_empty_scan=false"]
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    with HeldCommand("sim:0.5", *args, env=env, **quiet) as held:
        held.wait_held()
        assert list(tmp_path.glob("krlgen-sweep-*/condition0")), "no rebuilt program"
        held.process.send_signal(signal.SIGTERM)
        assert held.process.wait(timeout=30) == 128 + signal.SIGTERM
    assert not list(tmp_path.glob("krlgen-sweep-*")), "the rebuilt programs' folder stayed"
