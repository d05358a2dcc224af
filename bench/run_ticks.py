"""Benchmark: interpreter and controller cost per 12 ms tick running the generated pick program.

Run by hand: `.venv/bin/python bench/run_ticks.py [runs]`. Builds samples/cell.yaml, runs
PICK_DLO on the controller model against the ideal cell (no physics) `runs` times, and prints the
wall time per IPO tick with the ideal cell's own cost taken out (goal: at most 100 us per tick,
i.e. at least 120 times faster than real time), and how the time splits.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from krlgen.generate.render import render_skill
from krlgen.model.cell import load_cell
from verifier.cell.ideal_cell import IdealCell
from verifier.controller.kinematics import start_axes
from verifier.controller.krc import Controller
from verifier.krl.parser import decode_source, parse_text
from verifier.krl.program_tree import KrlModule, ProgramTree

GOAL_US = 100.0


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    cell = load_cell(ROOT / "samples" / "cell.yaml")
    files = render_skill(cell, "cell.yaml")
    module = KrlModule(name="PICK_DLO", folder=ROOT)
    module.code = parse_text(decode_source(files["R1/Program/PICK_DLO.src"]), "PICK_DLO.src")
    module.data = parse_text(decode_source(files["R1/Program/PICK_DLO.dat"]), "PICK_DLO.dat")
    args = (cell.skill.v_scan, cell.skill.v_feed)
    per_tick, hook_share = [], []
    for _ in range(runs):
        tree = ProgramTree(modules=[module], by_name={"PICK_DLO": module})
        controller = Controller(tree, axes=start_axes(cell))
        sensor = IdealCell(cell)
        hook_s = [0.0]

        def timed_hook(c, sensor=sensor, hook_s=hook_s):
            t = time.perf_counter()
            sensor(c)
            hook_s[0] += time.perf_counter() - t

        controller.tick_hooks.append(timed_hook)
        start = time.perf_counter()
        result = controller.run("PICK_DLO", args, until_s=60.0)
        wall = time.perf_counter() - start
        assert result.status == "ok", result.error and result.error.text
        ticks = round(result.time_s / controller.tick_s)
        per_tick.append((wall - hook_s[0]) / ticks * 1e6)
        hook_share.append(hook_s[0] / ticks * 1e6)
    med = statistics.median(per_tick)
    print(
        f"PICK_DLO on the ideal cell, {runs} runs of {ticks} ticks ({result.time_s:.2f} s simulated):"
    )
    print(
        f"  controller + interpreter: median {med:.1f} us per tick "
        f"(min {min(per_tick):.1f}, max {max(per_tick):.1f}); goal {GOAL_US:.0f} us: ratio {med / GOAL_US:.2f}"
    )
    print(f"  faster than real time: {12000 / med:.0f}x (goal 120x)")
    print(
        f"  the ideal cell's barriers (not counted): median {statistics.median(hook_share):.1f} us per tick"
    )


if __name__ == "__main__":
    main()
