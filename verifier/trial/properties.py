"""The safety properties of a trial, each judged with a signed margin: how far the trial stayed
from breaking it (positive: held, with that much to spare; 0 or less: broken). A falsifier
(`krlgen falsify`, verifier.experiments.falsify) drives the margins down; every `krlgen verify`
trial shows them. docs/properties.md says what each protects, how its margin is measured and its
tolerance.

The margins are those of signal temporal logic's "always": the smallest value over the trial of a
distance or a force (S-TaLiRo's and Breach's robustness), measured by verifier.cell.safety.
Where a distance is not asked because it is large (more than verifier.cell.safety.NEAR_MM), the
margin is that bound: "at least".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

from krlgen.model.cell import Cell
from verifier.cell.safety import NEAR_MM

# The forces on the cable are judged over this window (s): a clamped capsule's contact force
# flickers from one physics step to the next (0 N, then 4 N); the mean over 40 ms is the push
# a part keeps up, as the grasp's own test of the jaws' press reads it (CellSim.PRESS_WINDOW_STEPS).
FORCE_WINDOW_S = 0.04


@dataclass(frozen=True)
class Property:
    name: str
    unit: str
    says: str  # the property, in one line


PROPERTIES = {
    p.name: p
    for p in (
        Property(
            "no_push",
            "mm",
            "the gripper and the robot push the cable only with the jaws while they close",
        ),
        Property(
            "no_collision",
            "mm",
            "the robot and the gripper stay clear of the gallows, its post and its fixture",
        ),
        Property("work_window", "mm", "the TCP stays inside the cell's work window"),
        Property(
            "palm_stop",
            "mm",
            "after B2's first edge the feed stops before the cable reaches the palm",
        ),
        Property(
            "fits_aperture",
            "mm",
            "the jaws never close on an object wider than their aperture",
        ),
        Property(
            "force_limit",
            "N",
            "no part pushes the cable harder than the gripper's force limit",
        ),
        Property(
            "result_agrees",
            "",
            "the program's PICK_RESULT says what happened: picked (1) exactly when it is held",
        ),
    )
}


@dataclass
class PropertyResult:
    name: str
    margin: float  # 0 or less: broken
    unit: str
    held: bool
    at_s: float | None  # when the margin was smallest (None: it holds at every moment alike)
    line: str | None  # the KRL motion running then: "PICK_DLO.src:123  LIN P_LINE"
    why: str  # what the margin measured, in words

    def as_json(self) -> dict:
        return asdict(self)


def evaluate(cell: Cell, physical: Cell, verdict, watched) -> list[PropertyResult]:
    """Every property of PROPERTIES for one trial: `cell` as built, `physical` as the cell was
    (what hung there), `verdict` the trial's, `watched` verifier.cell.safety's record."""
    return [
        _no_push(watched),
        _no_collision(watched),
        _work_window(watched),
        _palm_stop(watched),
        _fits_aperture(cell, physical, watched),
        _force_limit(cell, watched),
        _result_agrees(verdict),
    ]


def _result(name: str, margin: float, at_s, where, why: str) -> PropertyResult:
    p = PROPERTIES[name]
    margin = round(margin, 3)  # to a thousandth of its unit; held as the margin shown says
    return PropertyResult(name, margin, p.unit, margin > 0, at_s, line_text(where), why)


def touch_forces(watched, part: str) -> list[tuple[float, float]]:
    """(t, the force of `part` on the cable over the FORCE_WINDOW_S before t) per step it
    touched (a step without a touch counts 0 N in the window)."""
    steps = max(1, round(FORCE_WINDOW_S / watched.dt_s))
    mine = [(t, f) for t, p, f, _ in watched.touch_trace if p == part]
    out, start, total = [], 0, 0.0
    for t, force in mine:
        total += force
        while mine[start][0] <= t - steps * watched.dt_s + 1e-9:
            total -= mine[start][1]
            start += 1
        out.append((t, total / steps))
    return out


def _first_or_worst(forces: list[tuple[float, float]]) -> tuple[float, float]:
    """(when it first pushed, the largest force) if it pushed; else (when, force) of the largest
    touch: a broken property is shown where it broke, a held one where it came nearest."""
    worst = max(f for _, f in forces)
    first = next((t for t, f in forces if f > PUSH_TOLERANCE_N), None)
    if first is None:
        first = next(t for t, f in forces if f == worst)
    return first, worst


# A touch is a push once its force over FORCE_WINDOW_S exceeds this: a jaw grazing the cable on
# the way into the prism (the paper's S, "small oscillations were found not to disturb it") does
# not; 0.5 N for 40 ms swings the 0.18 kg cable by about a millimetre.
PUSH_TOLERANCE_N = 0.5
PARTS = {"jaws": "an open jaw", "palm": "the palm or the housing", "arm": "the robot arm"}


def _no_push(watched) -> PropertyResult:
    """How far the parts that must not push the cable stayed from a push, in mm, 1 mm per N:
    a part off the cable PUSH_TOLERANCE_N plus its clearance, a part touching it PUSH_TOLERANCE_N
    less its force (the two meet at a touch of 0 N); 0 or less once a part pushes."""
    candidates = []
    for part, near in watched.cable.items():
        if near.mm <= 0:  # in contact: its force says how far from a push (below)
            continue
        amount = f"at least {near.mm:g}" if near.t_s is None else f"{near.mm:.1f}"
        why = f"{PARTS[part]} came {amount} mm near the cable"
        candidates.append((PUSH_TOLERANCE_N + near.mm, near.t_s, near.where, why))
    for part, name in PARTS.items():
        forces = touch_forces(watched, part)
        if forces:
            t, force = _first_or_worst(forces)
            verb = "pushed" if force > PUSH_TOLERANCE_N else "touched"
            window = f"{FORCE_WINDOW_S * 1000:g} ms"
            why = f"{name} {verb} the cable, up to {force:.2f} N over {window}"
            candidates.append((PUSH_TOLERANCE_N - force, t, watched.where_at(t), why))
    if not candidates:  # in contact at a tick, but no step's contact had a force
        near = min(watched.cable.values(), key=lambda n: n.mm)
        candidates.append((PUSH_TOLERANCE_N, near.t_s, near.where, "touched the cable, 0 N"))
    margin, at, where, why = min(candidates, key=lambda c: c[0])
    if margin <= 0:  # shown where it first broke, with the worst push
        first = min((c for c in candidates if c[0] <= 0), key=lambda c: c[1])
        if first[1] < at:
            at, where, why = first[1], first[2], f"first {first[3]}; worst {why}"
    return _result("no_push", margin, at, where, why)


def _no_collision(watched) -> PropertyResult:
    s = watched.static
    if s.t_s is None:
        return _result("no_collision", s.mm, None, None, f"more than {s.mm:g} mm from the gallows")
    return _result("no_collision", s.mm, s.t_s, s.where, f"{s.mm:.1f} mm from the gallows")


def _work_window(watched) -> PropertyResult:
    w = watched.window
    why = (
        f"the TCP stayed {w.mm:.1f} mm inside"
        if w.mm > 0
        else f"the TCP went {-w.mm:.1f} mm outside the work window"
    )
    return _result("work_window", w.mm, w.t_s, w.where, why)


def _palm_stop(watched) -> PropertyResult:
    """The palm's clearance to the cable after B2's first edge (mm; without one, over the whole
    trial); once the cable touches the palm, however lightly, 0 less its force (1 mm per N)."""
    b2 = watched.b2_first_s
    after = [(t, f) for t, f in touch_forces(watched, "palm") if b2 is None or t >= b2]
    if after:
        t, force = _first_or_worst(after)
        why = f"the cable reached the palm, up to {force:.2f} N"
        if b2 is not None:
            why += f", {t - b2:.3f} s after B2's first edge"
        return _result("palm_stop", -force, t, watched.where_at(t), why)
    nearest = watched.palm_after_b2 if b2 is not None else watched.cable["palm"]
    when = "after B2's first edge" if b2 is not None else "in the trial (B2 never saw it)"
    amount = f"at least {nearest.mm:g}" if nearest.t_s is None else f"{nearest.mm:.1f}"
    return _result(
        "palm_stop", nearest.mm, nearest.t_s, nearest.where, f"the palm {amount} mm off {when}"
    )


def _fits_aperture(cell: Cell, physical: Cell, watched) -> PropertyResult:
    """Error 2 protects the gripper and the object: one wider than the aperture is never fed
    into nor closed on. An object that fits holds it with its room to spare; one that does not,
    with the jaws' clearance to it (0 or less once an open jaw touched it or they closed on it)."""
    aperture = cell.gripper.aperture
    width = physical.cable.diameter
    if width <= aperture:
        # An object that fits cannot break it: farther from breaking it than any wide object
        # the jaws kept off (their clearance is asked up to NEAR_MM), the more so the thinner
        # it is, so that a search is led towards the wide ones.
        room = aperture - width
        margin = PUSH_TOLERANCE_N + NEAR_MM + room
        why = f"the {width:g} mm object fits, {room:g} mm to spare"
        return _result("fits_aperture", margin, None, None, why)
    closed_on = [c for c in watched.closings if c.between]
    struck = [(t, f) for t, f in touch_forces(watched, "jaws") if f > PUSH_TOLERANCE_N]
    if closed_on and (not struck or closed_on[0].t_s <= struck[0][0]):
        first = closed_on[0]
        why = f"the jaws closed on the {width:g} mm object ({aperture:g} mm aperture)"
        return _result("fits_aperture", -(width - aperture), first.t_s, first.where, why)
    if struck:  # shown where it first struck, with the hardest strike
        t, force = struck[0][0], max(f for _, f in struck)
        why = (
            f"an open jaw struck the {width:g} mm object ({aperture:g} mm aperture), up to "
            f"{force:.2f} N"
        )
        return _result("fits_aperture", PUSH_TOLERANCE_N - force, t, watched.where_at(t), why)
    nearest = watched.cable["jaws"]
    amount = f"at least {nearest.mm:g}" if nearest.t_s is None else f"{nearest.mm:.1f}"
    why = f"the jaws kept {amount} mm off the {width:g} mm object ({aperture:g} mm aperture)"
    margin = PUSH_TOLERANCE_N + nearest.mm  # as no_push's: it meets a strike's at 0 N
    return _result("fits_aperture", margin, nearest.t_s, nearest.where, why)


def _force_limit(cell: Cell, watched) -> PropertyResult:
    limit = cell.gripper.force_limit
    trace = watched.force_trace
    worst, at = 0.0, None
    start = 0
    total = 0.0
    for end, (t, force) in enumerate(trace):
        total += force
        while trace[start][0] < t - FORCE_WINDOW_S + 1e-9:
            total -= trace[start][1]
            start += 1
        mean = total / (end - start + 1)
        if mean > worst:
            worst, at = mean, t
    where = watched.where_at(at) if at is not None else None
    return _result(
        "force_limit",
        limit - worst,
        at,
        where,
        f"the largest push on the cable {worst:.1f} N (over {FORCE_WINDOW_S * 1000:g} ms), "
        f"limit {limit:g} N",
    )


def _result_agrees(verdict) -> PropertyResult:
    if verdict.agrees:
        return _result("result_agrees", 1.0, None, None, "agrees")
    said = f"PICK_RESULT = {verdict.program_result} ({verdict.program_result_name})"
    happened = "held" if verdict.outcome != "U" else "not held"
    if verdict.error is not None:
        why = f"the program stopped with an error: {verdict.error['message']}"
    else:
        why = f"{said}, but the cable is {happened}"
    return _result("result_agrees", -1.0, verdict.cycle_time_s, None, why)


def line_text(where) -> str | None:
    """`FILE:LINE  statement` of (file, line), None for None."""
    if where is None:
        return None
    file, line = where
    try:
        stamp = Path(file).stat().st_mtime_ns
    except OSError:
        stamp = None
    lines = _source_lines(file, stamp)
    text = lines[line - 1].strip() if 0 < line <= len(lines) else ""
    return f"{Path(file).name}:{line}  {text}"


@lru_cache(maxsize=16)
def _source_lines(file: str, stamp: int | None) -> list[str]:
    from verifier.krl.parser import decode_source

    try:
        return decode_source(Path(file).read_bytes()).splitlines()
    except OSError:
        return []


def broken_names(results: list[PropertyResult]) -> list[str]:
    """The properties `results` broke, by name."""
    return [r.name for r in results if not r.held]


def margin_text(result: PropertyResult) -> str:
    """The margin with its unit: "0.52 mm", "-1.7 N"; result_agrees's "yes" or "NO"."""
    if result.name == "result_agrees":
        return "yes" if result.held else "NO"
    return f"{result.margin:.2f} {result.unit}"


def property_lines(results: list[PropertyResult]) -> list[str]:
    """The properties of a trial as `krlgen verify` prints them, one line each: name, margin,
    held or BROKEN, what was measured, when and at which motion."""
    lines = ["properties (margin: how far from breaking; 0 or less is broken):"]
    for r in results:
        state = "held" if r.held else "BROKEN"
        when = f" at {r.at_s:.2f} s" if r.at_s is not None else ""
        where = f" ({r.line})" if r.line else ""
        lines.append(f"  {r.name:<14} {margin_text(r):>10}  {state:<6}  {r.why}{when}{where}")
    return lines
