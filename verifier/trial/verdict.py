"""The verdict of one trial: what physically happened (S, f, U), what the program said, and why.

S: the cable is held between the jaws and lies in the prism (a jaw may have touched it on the
way). f: held, but not lying correctly, off the prism's apex (the reason given says whether a jaw
struck it before the grip). U: not held. The program's own
result (PICK_RESULT) is reported beside it; a program that says it picked the cable while nothing
is held is a silent failure, the worst outcome a verifier can find.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from krlgen.generate.render import RESULTS
from krlgen.model.cell import Cell

RESULT_NAMES = {r.code: r.name for r in RESULTS}
RES_OK = next(r.code for r in RESULTS if r.name == "RES_OK")


@dataclass
class Verdict:
    outcome: str  # "S", "f" or "U"
    why: str
    program_result: int | None
    program_result_name: str
    agrees: bool
    silent_failure: bool
    cycle_time_s: float
    grasp_error_mm: dict | None  # {"eta": ..., "xi": ...}: the program's P_GRIP minus the cable
    max_contact_force_n: float
    seed: int
    error: dict | None = None  # a runtime error of the program
    tries: int | None = None  # PICK_TRIES: the tries of the skill (1 + the grasp retries)
    steps: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    # With coverage: {file name: {line: times run}} (verifier.trial.coverage); None without.
    lines_run: dict[str, dict[int, int]] | None = None
    # The safety properties and their margins (verifier.trial.properties.PropertyResult).
    properties: list = field(default_factory=list)

    def as_json(self) -> dict:
        """The verdict as JSON; the lines run are left to verifier.trial.coverage's own object."""
        out = asdict(self)
        del out["lines_run"]
        return out


def classify(grasp) -> tuple[str, str]:
    """S, f or U from the cell's grasp state, with the reason in words."""
    if not grasp.held:
        if grasp.cable_in_jaws_mm is None:
            return "U", "the cable is not between the jaws"
        return "U", "the jaws do not hold the cable"
    if not grasp.in_prism:
        if grasp.jaw_touched_before_grip:
            return "f", "held, but not in the prism: a jaw struck the cable before the grip"
        return "f", "held, but the cable does not lie in the prism"
    if grasp.jaw_touched_before_grip:
        return "S", "held between the jaws, lying in the prism (a jaw touched it on the way)"
    return "S", "held between the jaws, lying in the prism"


def grasp_error(cell: Cell, grip: dict | None, cable_xy: tuple[float, float] | None) -> dict | None:
    """Where the program put the cable (P_GRIP) against where it is, along eta and xi (mm)."""
    if not grip or cable_xy is None or grip.get("X") is None:
        return None
    dx, dy = grip["X"] - cable_xy[0], grip["Y"] - cable_xy[1]
    eta, xi = cell.eta, cell.xi
    return {"eta": dx * eta[0] + dy * eta[1], "xi": dx * xi[0] + dy * xi[1]}


def steps_of(cell: Cell, events: list[dict]) -> list[dict]:
    """The skill's steps with their times, read from the run's events."""
    ir = cell.skill.interrupts
    io = cell.io
    names = {
        ir.b1_begin: "B1 first edge",
        ir.b1_end: "B1 second edge",
        ir.b2_begin: "B2 first edge",
        ir.b2_end: "B2 second edge",
        ir.too_large: "too-large guard",
    }
    steps = []
    for e in events:
        if e["kind"] == "interrupt" and e["number"] in names:
            steps.append({"t": e["t"], "step": names[e["number"]]})
        elif e["kind"] == "output" and e["value"]:
            if e["index"] == io.gripper_open_out:
                steps.append({"t": e["t"], "step": "open the gripper"})
            elif e["index"] == io.gripper_close_out:
                steps.append({"t": e["t"], "step": "close the gripper"})
        elif e["kind"] in ("brake", "resume"):
            steps.append({"t": e["t"], "step": e["kind"]})
        elif e["kind"] == "message":
            text = f"{e['module']}: {e['text']}" if e["module"] else e["text"]
            steps.append({"t": e["t"], "step": f"message to the operator ({text})"})
    return steps


def verdict_of(
    cell: Cell,
    seed: int,
    result,
    globals_: dict,
    grasp,
    cable_xy: tuple[float, float] | None = None,
) -> Verdict:
    """The verdict of one finished trial; `cable_xy` is where the cable hung before the robot
    moved (default: where it is now)."""
    outcome, why = classify(grasp)
    code = globals_.get("PICK_RESULT")
    picked = code == RES_OK
    error = None
    if result.error is not None:
        error = result.error.as_json()
        why += f"; the program stopped with an error: {result.error.text}"
    agrees = picked == (outcome != "U") and error is None
    return Verdict(
        outcome=outcome,
        why=why,
        program_result=code,
        program_result_name=RESULT_NAMES.get(code, "unknown"),
        agrees=agrees,
        silent_failure=picked and outcome == "U",
        cycle_time_s=result.time_s,
        grasp_error_mm=(
            grasp_error(cell, globals_.get("P_GRIP"), cable_xy or grasp.cable_xy_mm)
            if picked
            else None
        ),
        max_contact_force_n=grasp.max_contact_force_n,
        seed=seed,
        error=error,
        tries=globals_.get("PICK_TRIES"),
        steps=steps_of(cell, result.events),
        events=result.events,
    )
