"""The `krlgen` command line in the tests: in-process through click, or as the installed console
script, and the exit code each run must end with (0 success, 1 refused or failed, 2 bad input).

In-process with `catch_exceptions=False` an exception propagates out of the test, so nothing can
look at the output for a traceback. To assert that a command ends cleanly, invoke it with
`catch_exceptions=True` and ask `exit_code_of`: an exception is then a failed assertion that
shows its traceback, not an exit code 1 that passes for a refusal.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Self

from click.testing import CliRunner, Result

from krlgen.cli import main

# The console script that `pip install` put beside the interpreter running the tests.
KRLGEN = Path(sys.executable).parent / "krlgen"


def invoke(*args: object, catch_exceptions: bool = False) -> Result:
    """Run `krlgen ARGS...` in-process; returns click's Result (exit_code, stdout, stderr)."""
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=catch_exceptions)


def exit_code_of(result: Result) -> int:
    """The code the command exited with; fails if an exception other than an exit ended it."""
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        crash = "".join(traceback.format_exception(result.exception))
        raise AssertionError(f"krlgen ended in an exception, not an exit:\n{crash}{result.output}")
    return result.exit_code


def run_krlgen(*args: object, **options) -> subprocess.CompletedProcess:
    """Run the installed `krlgen ARGS...` as a process; its text output is captured."""
    return subprocess.run(
        [str(KRLGEN), *map(str, args)], capture_output=True, text=True, check=False, **options
    )


def built_sample(folder: Path, sample: str = "cell") -> Path:
    """`krlgen build samples/SAMPLE.yaml -o FOLDER/KRC`; the tree's folder."""
    from support import SAMPLES

    out = folder / "KRC"
    result = invoke("build", SAMPLES / f"{sample}.yaml", "-o", out)
    assert result.exit_code == 0, result.output
    return out


HELD = Path(__file__).with_name("held.py")


class HeldCommand:
    """`krlgen ARGS...` as a process of its own (its own process group, as a terminal starts it),
    held at MOMENT of its work (tests/support/held.py) until the test signals it."""

    def __init__(self, moment: str, *args: object, **popen):
        self._read, write = os.pipe()
        popen.setdefault("start_new_session", True)
        self.process = subprocess.Popen(
            [sys.executable, str(HELD), str(write), moment, *map(str, args)],
            pass_fds=(write,),
            **popen,
        )
        os.close(write)
        self.pid = self.process.pid
        self._seen = b""

    def wait_held(self, count: int = 1, timeout_s: float = 120.0) -> list[int]:
        """The pids of the first `count` processes held; fails if the command ends first."""
        deadline = time.monotonic() + timeout_s
        while self._seen.count(b"\n") < count:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([self._read], [], [], max(left, 0))
            chunk = os.read(self._read, 4096) if ready else b""
            if not chunk:
                self.process.kill()
                _, err = self.process.communicate()
                raise AssertionError(
                    "the command ended (or stalled) before its work reached the moment it is "
                    f"held at: exit {self.process.returncode}\n{err or ''}"
                )
            self._seen += chunk
        return [int(line.split()[1]) for line in self._seen.decode().splitlines()[:count]]

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        if self.process.poll() is None:
            os.killpg(self.pid, signal.SIGKILL)
            self.process.wait()
        os.close(self._read)
