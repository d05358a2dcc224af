"""Benchmark: one trial of `krlgen verify` on the sample cell (seed 1, about 2.7 s simulated).

Run by hand: `.venv/bin/python bench/verify_trial.py [runs]`. Builds samples/cell.yaml into a
temporary tree and, after the imports, times `verifier.trial.verify.trial` `runs` times (goal: at most
0.2 s of CPU time on one core, median; issue 16). A first trial logs the controller's axes and gripper
valves at every tick; replaying them into a fresh CellSim without the controller and the
interpreter gives the cost of the physics of the same trial alone, and the verifier's overhead
over it (goal: at most 25 %). The two are interleaved (timing noise on a shared machine
reaches a factor of 2). Last, the process's peak memory (goal: at most 300 MB).
"""

from __future__ import annotations

import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from krlgen.generate.output import write_tree
from krlgen.generate.render import PROGRAM_DIR, render_skill
from krlgen.model.cell import load_cell
from verifier.cell.physical_cell import CellSim
from verifier.trial.verify import sim_parameters, trial

SEED = 1
GOAL_TRIAL_S = 0.2
GOAL_OVERHEAD = 0.25
GOAL_PEAK_MB = 300.0


class CommandLog:
    """A trial's recorder that keeps only what the cell followed: per tick the time, the axes and
    the two valves, and the barriers' switchings."""

    def __init__(self):
        self.ticks: list[tuple[float, tuple[float, ...], bool, bool]] = []
        self.switches: list = []

    def attach(self, controller, sim) -> None:
        io = sim.cell.io

        def log(c) -> None:
            opening, closing = c.outputs[io.gripper_open_out], c.outputs[io.gripper_close_out]
            self.ticks.append((c.time_s, tuple(c.main_run.axes), opening, closing))

        controller.tick_hooks.append(log)

    def finish(self, controller, sim) -> None:
        self.switches = list(sim.switches)


def replay(cell, log: CommandLog) -> list:
    """The physics of the logged trial alone: the cell built and settled, then stepped along the
    logged axes and valves, and the grasp judged (the jaws let come to rest, their force read
    over 40 ms: physics the verdict needs); the barriers' switchings."""
    with CellSim(cell, SEED, visuals=False, once=True, **sim_parameters(cell)) as sim:
        t0, axes0, _, _ = log.ticks[0]
        sim.reset(axes0, t0)
        for time_s, axes, opening, closing in log.ticks:
            sim.command_gripper(opening, closing)
            sim.follow(time_s, axes)
        sim.grasp()
        return list(sim.switches)


def cpu(fn, *args) -> tuple[float, float, object]:
    """CPU and wall seconds of `fn(*args)`, and its value."""
    c, w = time.process_time(), time.perf_counter()
    value = fn(*args)
    return time.process_time() - c, time.perf_counter() - w, value


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    cell_file = ROOT / "samples" / "cell.yaml"
    cell = load_cell(cell_file)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "KRC"
        write_tree(out, render_skill(cell, str(cell_file)), cell_file)
        folder = out / PROGRAM_DIR

        log = CommandLog()
        verdict = trial(cell, folder, SEED, recorder=log)
        assert verdict.outcome == "S", verdict.why
        assert replay(cell, log) == log.switches, "the replay is not the trial's physics"

        trial_cpu, trial_wall, physics_cpu = [], [], []
        for _ in range(runs):
            c, w, _ = cpu(trial, cell, folder, SEED)
            trial_cpu.append(c)
            trial_wall.append(w)
            physics_cpu.append(cpu(replay, cell, log)[0])
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux

    med, phys = statistics.median(trial_cpu), statistics.median(physics_cpu)
    overhead = (med - phys) / phys
    print(
        f"krlgen verify, samples/cell.yaml seed {SEED}: {verdict.cycle_time_s:.2f} s simulated, "
        f"{len(log.ticks)} ticks, {runs} runs"
    )
    print(
        f"  one trial: median {med:.3f} s CPU (min {min(trial_cpu):.3f}, max {max(trial_cpu):.3f};"
        f" wall median {statistics.median(trial_wall):.3f} s); goal {GOAL_TRIAL_S} s: "
        f"ratio {med / GOAL_TRIAL_S:.2f}"
    )
    print(
        f"  the same trial's physics alone (build, settle, replay): median {phys:.3f} s CPU "
        f"(min {min(physics_cpu):.3f}, max {max(physics_cpu):.3f})"
    )
    print(
        f"  verifier's overhead over the physics: {overhead:+.1%}; goal {GOAL_OVERHEAD:.0%}: "
        f"ratio {overhead / GOAL_OVERHEAD:.2f}"
    )
    print(
        f"  peak memory of the process: {peak_mb:.0f} MB; goal {GOAL_PEAK_MB:.0f} MB: "
        f"ratio {peak_mb / GOAL_PEAK_MB:.2f}"
    )


if __name__ == "__main__":
    main()
