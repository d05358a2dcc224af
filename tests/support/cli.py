"""The `krlgen` command line in the tests: in-process through click, or as the installed console
script, and the exit code each run must end with (0 success, 1 refused or failed, 2 bad input).

In-process with `catch_exceptions=False` an exception propagates out of the test, so nothing can
look at the output for a traceback. To assert that a command ends cleanly, invoke it with
`catch_exceptions=True` and ask `exit_code_of`: an exception is then a failed assertion that
shows its traceback, not an exit code 1 that passes for a refusal.
"""

from __future__ import annotations

import subprocess
import sys
import traceback
from pathlib import Path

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
