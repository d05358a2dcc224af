"""`krlgen verify`: the files of a built controller tree, run against the physical cell.

One trial: load the tree's program folder, start the controller at the cell's start pose, attach
the PyBullet cell drawn by the seed, call the skill with the cell's v_S and v_F, and judge the
cell when the program has ended (verifier.trial.verdict).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from krlgen.generate.output import (
    COMMIT_DIR,
    MANIFEST,
    failed_commit,
    interrupted_commit,
    read_manifest,
    sha256,
)
from krlgen.generate.render import PROGRAM_DIR
from krlgen.model.cell import B1_SPOTS, Cell, load_cell
from krlgen.model.diagnostics import Finding, InputError
from verifier.controller.krc import Controller
from verifier.krl.program_tree import KRL_SUFFIXES, ProgramTree, load_tree
from verifier.trial.properties import evaluate
from verifier.trial.verdict import Verdict, verdict_of

if TYPE_CHECKING:  # matplotlib and the renderer only load for --report
    from verifier.trial.report import TrialRecorder
    from verifier.trial.scenario import Scenario


def locate(krc: Path, cell_file: str | None) -> tuple[Cell, Path, list[str]]:
    """The cell, the program folder and notes (edited files) of what `krlgen build` wrote."""
    if interrupted_commit(krc):
        why = failed_commit(krc)
        if why:
            message = (
                f"the last krlgen build into {krc} failed while moving its files into place "
                f"({why}), so they may be part old, part new: fix that and build again"
            )
        else:
            message = (
                f"a krlgen build into {krc} was killed while moving its files into place, so "
                "they may be part old, part new: build again (it finishes the interrupted build "
                "first)"
            )
        raise InputError([Finding(str(krc / COMMIT_DIR), 1, 1, message)])
    if krc.is_file():
        hint = (
            f"this is a cell file, not a built tree: build it first (`krlgen build {krc} -o KRC`), "
            "then verify KRC"
            if krc.suffix.lower() in (".yaml", ".yml")
            else "a file, not the folder `krlgen build` wrote"
        )
        raise InputError([Finding(str(krc), 1, 1, hint)])
    manifest = read_manifest(krc)
    notes = []
    named = manifest.get("cell_file")
    if manifest and not isinstance(named, str):
        raise InputError(
            [
                Finding(
                    str(krc / MANIFEST),
                    1,
                    1,
                    f"cell_file is {named!r}, not a path: the manifest is damaged; build again",
                )
            ]
        )
    given = cell_file is not None
    if cell_file is None:
        if not manifest:
            raise InputError(
                [
                    Finding(
                        str(krc / MANIFEST),
                        1,
                        1,
                        "no manifest: build the cell with "
                        "`krlgen build CELL.yaml -o DIR` first, or give --cell",
                    )
                ]
            )
        cell_file = manifest["cell_file"]
        if not Path(cell_file).is_file():
            raise InputError(
                [
                    Finding(
                        str(krc / MANIFEST),
                        1,
                        1,
                        f"the cell file {cell_file} it names is gone; give --cell",
                    )
                ]
            )
    cell = load_cell(cell_file)
    # The manifest keeps the digest of the cell file the tree was built from.
    if manifest and sha256(Path(cell_file).read_bytes()) != manifest.get("cell_sha256"):
        notes.append(
            f"{krc} was built from {named}, not from {cell_file} as it is now: its program is "
            f"verified against {cell_file}, the cell it may not have been built for"
            if given
            else f"{cell_file} was changed since {krc} was built from it: the program is "
            "verified against the cell file as it is now; build again to bring them together"
        )
    folder = krc / PROGRAM_DIR
    program = folder / f"{cell.skill.name}.src"
    if not program.is_file():
        raise InputError(
            [Finding(str(program), 1, 1, f"not found: is {krc} the tree built from {cell_file}?")]
        )
    for rel, digest in manifest.get("files", {}).items():
        path = krc / rel
        if path.is_file() and sha256(path.read_bytes()) != digest:
            notes.append(f"{path} was changed since krlgen wrote it; it is verified as it is")
    return cell, folder, notes


_TREES: dict = {}


def program_tree(folder: Path) -> ProgramTree:
    """The parsed KRL files of `folder`; parsed once per process while the files stay the same
    (a sweep runs many trials of one program, and the syntax tree is never changed)."""
    files = [
        p for p in sorted(folder.iterdir()) if p.is_file() and p.suffix.lower() in KRL_SUFFIXES
    ]
    key = (
        str(folder.resolve()),
        tuple((p.name, p.stat().st_mtime_ns, p.stat().st_size) for p in files),
    )
    tree = _TREES.get(key)
    if tree is None:
        tree = load_tree(files)
        if tree.syntax_errors:
            raise InputError(
                [Finding(e.file, e.line, e.column, e.message) for e in tree.syntax_errors]
            )
        _TREES.clear()
        _TREES[key] = tree
    return tree


def trial(
    cell: Cell,
    folder: Path,
    seed: int,
    until_s: float = 60.0,
    gui: bool = False,
    recorder: TrialRecorder | None = None,
    coverage: bool = False,
    faults: tuple = (),
    scenario: Scenario | None = None,
) -> Verdict:
    """One seeded trial of the skill in `folder` against the physical cell; a `recorder`
    (verifier.trial.report's, for `--report`; anything with its `attach(controller, sim)` and
    `finish(controller, sim)`) logs the ticks and renders the cell as it goes. With `coverage`
    the verdict carries the lines run (verifier.trial.coverage). `faults` (verifier.trial.faults)
    break the physical cell's devices, change what it is built from or the velocities the skill
    is called with. A `scenario` (verifier.trial.scenario) gives what the seed would draw of
    the physical cell and what the operator does; the seed is then the scenario's."""
    from verifier.cell.physical_cell import CellSim, Placement
    from verifier.cell.safety import SafetyWatch

    tree = program_tree(folder)
    physical = cell
    placement = None
    stops = tuple((s.at, s.at + s.duration) for s in cell.operation.stops)
    override_changes: tuple = ()
    if scenario is not None:
        physical = scenario.physical_cell(cell)
        placement = Placement(scenario.fixture_mm, scenario.bend_deg, scenario.bend_heading_deg)
        stops = scenario.operator_stops(cell)
        override_changes = scenario.override_changes
        seed = scenario.seed
        until_s = scenario.until_s
    for fault in faults:
        physical = fault.physical_cell(physical)
    with_cable = all(fault.with_cable for fault in faults)
    parameters = sim_parameters(physical, taught=cell)
    with CellSim(
        physical,
        seed,
        gui=gui,
        with_cable=with_cable,
        visuals=recorder is not None,  # only a report renders the cell
        once=True,
        placement=placement,
        **parameters,
    ) as sim:
        operation = physical.operation
        controller = Controller(
            tree,
            profile=cell.robot.kss_profile,
            axes=sim.start_axes,
            input_delay_s=cell.simulation.input_delay,
            coverage=coverage,
            mode=operation.mode,
            override=operation.override,
            operator_stops=stops,
            override_changes=override_changes,
        )
        sim.device_faults = tuple(faults)
        sim.attach(controller)
        for fault in faults:
            fault.attach(controller, sim)
        watch = SafetyWatch(sim, cell)
        controller.tick_hooks.append(watch)
        # Where the cable hung before the robot moved: what the program measures (the feed may
        # push it aside later, and the grasp error must not hide that).
        at_rest = sim.cable_at(physical.skill.start.z)
        if recorder is not None:
            recorder.attach(controller, sim)
        velocities = (cell.skill.v_scan, cell.skill.v_feed)
        if scenario is not None:
            velocities = scenario.velocities(cell)
        for fault in faults:
            velocities = fault.call(*velocities)
        result = controller.run(cell.skill.name, tuple(velocities), until_s)
        if recorder is not None:
            recorder.finish(controller, sim)
        grasp = sim.grasp()
        watched = watch.finish(controller)
    cable_xy = at_rest or grasp.cable_xy_mm
    verdict = verdict_of(cell, seed, result, controller.data_lists(), grasp, cable_xy)
    verdict.properties = evaluate(cell, physical, verdict, watched)
    if controller.lines_run is not None:
        from verifier.trial.coverage import lines_by_file

        verdict.lines_run = lines_by_file(controller.lines_run)
    return verdict


def sim_parameters(cell: Cell, taught: Cell | None = None) -> dict:
    """The physical cell's model parameters from the cell file's `simulation` section; B1's
    sensitivity taught on `taught`'s cable (the nominal cell's, where a fault changed `cell`'s)."""
    from verifier.cell.barriers import (
        PULSE_SHARE,
        WHITE_CARD,
        OneWayOptics,
        ReflexGain,
        ReflexOptics,
        taught_sensitivity,
    )
    from verifier.cell.cable import CableModel
    from verifier.cell.gripper import GripperBuild

    b1, b2 = cell.simulation.b1, cell.simulation.b2
    # What the cell file does not give follows B1's light source and response time.
    given = b1.model_fields_set
    lens, far = B1_SPOTS[cell.barriers.b1.light]
    if "spot_diameter_lens" in given:
        lens = b1.spot_diameter_lens
    if "spot_diameter_far" in given:
        far = b1.spot_diameter_far
    period = b1.pulse_period
    if "pulse_period" not in given:
        period = PULSE_SHARE * cell.barriers.b1.response_time
    reflex = ReflexOptics(
        remission={
            "black_tape": b1.remission_black_tape,
            "coloured_bundle": b1.remission_coloured_bundle,
            "white_pvc": b1.remission_white_pvc,
        },
        remission_spread=b1.remission_spread,
        colour_spread=b1.colour_spread,
        spot_diameter_lens_mm=lens,
        spot_diameter_far_mm=far,
        gain_max=WHITE_CARD * b1.gain_black_tape / b1.remission_black_tape,
        sensitivity=None if b1.sensitivity == "taught" else b1.sensitivity,
        teach_reserve=b1.teach_reserve,
        hysteresis=b1.hysteresis,
        pulses=b1.pulses,
        pulse_period_s=period,
        noise=b1.noise,
    )
    taught = taught or cell
    gain = ReflexGain(reflex, taught.barriers.b1.range_min, taught.barriers.b1.range_max)
    sensitivity = taught_sensitivity(
        reflex,
        gain,
        taught.cable,
        taught.scan_distance,
    )
    return {
        "reflex": replace(reflex, sensitivity=sensitivity),
        "one_way": OneWayOptics(
            beam_diameter_mm=b2.beam_diameter,
            rays=b2.rays,
            blocked_share_on=b2.blocked_share_on,
            blocked_share_off=b2.blocked_share_off,
        ),
        "cable_model": CableModel(links=cell.simulation.cable_links),
        "gripper": GripperBuild(jaw_friction=cell.simulation.jaw_friction),
    }


def human(verdict: Verdict) -> str:
    """The verdict as a robot programmer reads it."""
    names = {"S": "successful", "f": "false (picked, not lying correctly)", "U": "unsuccessful"}
    agreement = "agrees" if verdict.agrees else "DISAGREES"
    result = f"PICK_RESULT = {verdict.program_result} ({verdict.program_result_name})"
    lines = [
        f"outcome: {verdict.outcome}, {names[verdict.outcome]}: {verdict.why}",
        f"program: {result}, {agreement} with the cell",
    ]
    if verdict.silent_failure:
        lines.append("SILENT FAILURE: the program reports success, but the cable is not held")
    if verdict.grasp_error_mm is not None:
        e = verdict.grasp_error_mm
        lines.append(
            f"where the program put the cable against where it is: eta {e['eta']:+.1f} mm, "
            f"xi {e['xi']:+.1f} mm"
        )
    lines.append(f"largest contact force on the cable: {verdict.max_contact_force_n:.1f} N")
    lines.append(f"cycle time: {verdict.cycle_time_s:.3f} s (seed {verdict.seed})")
    if verdict.properties:
        from verifier.trial.properties import property_lines

        lines += property_lines(verdict.properties)
    if verdict.steps:
        lines.append("steps:")
        lines += [f"  {s['t']:7.3f} s  {s['step']}" for s in verdict.steps]
    return "\n".join(lines)


def write_report(
    folder: Path, verdict: Verdict, recorder: TrialRecorder | None = None
) -> list[Path]:
    """verdict.json and events.csv into `folder`, and the pictures of `recorder`'s trial
    (verifier.trial.report); the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "verdict.json").write_text(json.dumps(verdict.as_json(), indent=1) + "\n")
    with open(folder / "events.csv", "w", encoding="utf-8") as f:
        f.write("t_s,kind,detail\n")
        for e in verdict.events:
            detail = ";".join(f"{k}={v}" for k, v in e.items() if k not in ("t", "kind"))
            f.write(f"{e['t']},{e['kind']},{detail}\n")
    written = [folder / "verdict.json", folder / "events.csv"]
    if recorder is not None:
        from verifier.trial.report import write_pictures

        written += write_pictures(folder, verdict, recorder)
    return written
