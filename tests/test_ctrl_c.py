"""Ctrl-C of a command that runs for a while ends it with one line and exit 130 (128 + SIGINT),
as a shell reports it: one trial, every fault once, and tune printed click's `Aborted!` and
exited 1, the code of a refusal. (The sweeps' own message, with how to resume, is
tests/verifier/test_sweep_signals.py's.) Each case starts the real command in its own process
group, as a terminal would, held in the middle of a trial (tests/support/held.py: at 0.5 s of
simulated time, its imports, cell and controller long under way), and interrupts it there: the
command cannot have ended before, however fast the machine or the code (waiting for 1.5 s of CPU
time raced a trial that had become faster than that)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from support import SAMPLES
from support.cli import HeldCommand, built_sample

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX signals")


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return built_sample(tmp_path_factory.mktemp("ctrl-c"))


@pytest.mark.slow
@pytest.mark.parametrize(
    "args",
    [
        ["verify", "{tree}", "--mode", "T1", "--override", "1"],  # one trial, slowed down
        ["verify", "{tree}", "--faults", "all", "--jobs", "1"],
        ["tune", str(SAMPLES / "cell.yaml"), "--target", "0.5", "--trials", "50", "--jobs", "1"],
    ],
    ids=["one trial", "faults all", "tune"],
)
def test_ctrl_c_ends_a_command_with_one_line_and_exit_130(tree, args):
    command = [a.format(tree=tree) for a in args]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE, "text": True}
    with HeldCommand("sim:0.5", *command, **quiet) as held:
        held.wait_held()
        os.killpg(held.pid, signal.SIGINT)
        _, err = held.process.communicate(timeout=60)
    assert held.process.returncode == 130, err
    assert err.strip().splitlines()[-1] == f"krlgen {args[0]}: interrupted"
    assert "Traceback" not in err and "Aborted!" not in err
