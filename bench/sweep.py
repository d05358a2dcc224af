"""Benchmark: sweeps of the sample cell as whole processes (issue 16's goals: 100 trials in at most
10 s wall on 2 cores, at most 150 MB per worker, and a cost per trial that stays the same from
100 to 10,000 trials).

Run by hand: `.venv/bin/python bench/sweep.py [N ...]` (default `100`). Builds samples/cell.yaml
into a temporary tree and runs `krlgen verify --trials N --jobs 2` for each N, then 100 trials
with `--jobs 1` for the speed-up; prints the wall time, trials/s and the peak memory of the
largest process (the parent or one of its workers: Linux's RUSAGE_CHILDREN keeps the largest of
the waited-for descendants). `bench/sweep.py 100 1000 10000` takes about half an hour.

The runs are timed as an installed krlgen runs: with Python's bytecode cached (one untimed trial
writes the caches first, and PYTHONDONTWRITEBYTECODE, which some sandboxes set, is dropped for
the runs): without the caches each process compiles krlgen's sources anew, about 0.2 s.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOAL_100_S = 10.0
GOAL_WORKER_MB = 150.0


# The environment of the runs: bytecode written and read, as on a user's machine.
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def run(krlgen: str, tree: Path, trials: int, jobs: int) -> tuple[float, float, str]:
    """Wall seconds, the largest process's peak memory so far (MB) and the table printed."""
    start = time.perf_counter()
    out = subprocess.run(
        [krlgen, "verify", str(tree), "--trials", str(trials), "--jobs", str(jobs)],
        cwd=ROOT,
        env=ENV,
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - start
    if out.returncode not in (0, 1):  # 1: some trials failed, which a sweep may report
        sys.exit(f"krlgen verify exited {out.returncode}: {out.stderr.strip()}")
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return wall, peak_mb, out.stdout


def main() -> None:
    counts = [int(a) for a in sys.argv[1:]] or [100]
    krlgen = str(Path(sys.executable).parent / "krlgen")
    tree = Path(tempfile.mkdtemp(prefix="krlgen-sweep-")) / "KRC"
    try:
        subprocess.run(
            [krlgen, "build", "samples/cell.yaml", "-o", str(tree)],
            check=True,
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            env=ENV,
        )
        run(krlgen, tree, 1, 1)  # untimed: writes the bytecode caches
        walls = {}
        for n in counts:
            wall, peak, table = run(krlgen, tree, n, 2)
            walls[n] = wall
            print(table.strip().splitlines()[-1] if table.strip() else "")
            print(
                f"{n} trials, --jobs 2: {wall:.1f} s wall, {n / wall:.2f} trials/s, "
                f"{wall / n * 1000:.0f} ms per trial; largest process so far {peak:.0f} MB "
                f"(goal {GOAL_WORKER_MB:.0f} MB: ratio {peak / GOAL_WORKER_MB:.2f})"
            )
        one, _, _ = run(krlgen, tree, 100, 1)
        two = walls.get(100) or run(krlgen, tree, 100, 2)[0]
    finally:
        shutil.rmtree(tree.parent, ignore_errors=True)
    print(
        f"100 trials: --jobs 2 {two:.1f} s (goal {GOAL_100_S:.0f} s: ratio {two / GOAL_100_S:.2f}); "
        f"--jobs 1 {one:.1f} s; speed-up {one / two:.2f}x"
    )


if __name__ == "__main__":
    main()
