"""Benchmark: the instructions one trial of `krlgen verify` executes, counted by valgrind.

Run by hand: `.venv/bin/python bench/trial_instructions.py [trials]` (default 4; about 20 s per
trial and 25 s more, under valgrind). Wall and CPU time on a shared machine swing by 10 % between
identical runs, more than most single changes to the trial's cost; the instructions a trial
executes do not. It runs the sample cell's trials (seeds 1..N) in one process under callgrind,
and again with no trial, and prints the difference per trial: the figure to compare before and
after a change (`git stash`, run, `git stash pop`, run). It is not the speed goal itself (issue
16's are in seconds, bench/verify_trial.py and bench/sweep.py): memory stalls and PyBullet's
copies cost more time per instruction than the interpreter's loop.

Both runs use a copy of krlgen's packages without their bytecode caches and write none
(PYTHONDONTWRITEBYTECODE): each compiles krlgen's sources anew, whatever caches the working tree
holds, and reads the installed libraries' caches as usual.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

TRIALS = """
import sys, tempfile
from pathlib import Path
root, n = Path(sys.argv[1]), int(sys.argv[2])
sys.path.insert(0, str(root))
from krlgen.generate.output import write_tree
from krlgen.generate.render import PROGRAM_DIR, render_skill
from krlgen.model.cell import load_cell
from verifier.trial.verify import trial
cell_file = root / "samples" / "cell.yaml"
cell = load_cell(cell_file)
out = Path(tempfile.mkdtemp()) / "KRC"
write_tree(out, render_skill(cell, str(cell_file)), cell_file)
for seed in range(1, n + 1):
    trial(cell, out / PROGRAM_DIR, seed)
"""


def instructions(trials: int, scratch: Path) -> int:
    """The instructions of a process that imports everything and runs `trials` trials of the
    copy in `scratch`."""
    log = scratch / f"callgrind.{trials}"
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    run = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={log}",
            sys.executable,
            "-c",
            TRIALS,
            str(scratch),
            str(trials),
        ],
        cwd=scratch,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    found = re.search(r"Collected : (\d+)", run.stderr)
    if run.returncode != 0 or found is None:
        sys.exit(f"valgrind failed (exit {run.returncode}):\n{run.stderr[-2000:]}")
    return int(found.group(1))


def main() -> None:
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    if shutil.which("valgrind") is None:
        sys.exit("bench/trial_instructions.py needs valgrind (apt install valgrind)")
    with tempfile.TemporaryDirectory(prefix="krlgen-instructions-") as tmp:
        scratch = Path(tmp)
        for part in ("krlgen", "verifier", "templates", "samples"):
            shutil.copytree(
                ROOT / part, scratch / part, ignore=shutil.ignore_patterns("__pycache__")
            )
        base = instructions(0, scratch)
        with_trials = instructions(trials, scratch)
    per_trial = (with_trials - base) / trials
    print(
        f"krlgen verify, samples/cell.yaml seeds 1..{trials}: {per_trial / 1e9:.3f} G instructions "
        f"per trial (imports and setup, {base / 1e9:.3f} G, subtracted)"
    )


if __name__ == "__main__":
    main()
