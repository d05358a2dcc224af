"""Ctrl-C of a command that runs for a while ends it with one line and exit 130 (128 + SIGINT),
as a shell reports it: one trial, every fault once, and tune printed click's `Aborted!` and
exited 1, the code of a refusal. (The sweeps' own message, with how to resume, is
tests/verifier/test_sweep_signals.py's.) Each case starts the real command in its own process
group, as a terminal would, and interrupts it once it has used 1.5 s of CPU, past its imports
(under 1 s) and into its trials."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support import SAMPLES
from support.cli import KRLGEN, built_sample

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


# Ctrl-C reaches krlgen as in a terminal even where the tests run with SIGINT ignored (a CI job
# started in the background inherits SIG_IGN, which exec keeps, and Python then installs no
# handler): the command is exec'd from a process that gave SIGINT its default disposition back.
AS_IN_A_TERMINAL = (
    "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
    "os.execv(sys.argv[1], sys.argv[1:])"
)


def cpu_s(pid: int) -> float:
    """The CPU seconds process `pid` has used (user and system), 0 once it has ended."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0.0
    utime, stime = stat.rpartition(")")[2].split()[11:13]
    return (int(utime) + int(stime)) / os.sysconf("SC_CLK_TCK")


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
    process = subprocess.Popen(
        [sys.executable, "-c", AS_IN_A_TERMINAL, str(KRLGEN), *(a.format(tree=tree) for a in args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while cpu_s(process.pid) < 1.5 and time.monotonic() < deadline:  # imports: under 1 s
        time.sleep(0.05)
    assert process.poll() is None, "the command ended before it could be interrupted"
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == f"krlgen {args[0]}: interrupted"
    assert "Traceback" not in err and "Aborted!" not in err
