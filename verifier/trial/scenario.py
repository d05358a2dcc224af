"""A scenario: every input of one trial written down, so that `krlgen verify KRC/ --scenario FILE`
replays it exactly. `krlgen falsify` writes one for each property it broke (verifier.experiments.
falsify); a robot programmer may write one by hand to try a case.

What the trial's seed would draw is given instead: where the plug hangs and how the cable is
bent, what hangs there (its diameter and surface: the cable form, or another object thicker than
the aperture), how far the robot stands from the taught start pose when the skill is called, the
velocities it is called with, and what the operator does (mode, override, override changes and
stops). The seed still draws what no scenario names: B1's pulses and noise, the surface's
remission. The program is the one built: a scenario changes the physical cell, never the KRL.

The file is YAML with the cell file's units:

    scenario: 1
    seed: 7
    cable: {fixture: {x: 150 mm, y: 262 mm, z: 1100 mm}, bend: 44 deg, bend_heading: 127 deg,
            diameter: 13 mm, surface: black_tape}
    start_offset: {x: 0 mm, y: 0 mm, z: 0 mm, a: 0 deg}
    call: {v_scan: 0.8 m/s, v_feed: 0.1 m/s}
    operator: {mode: T1, override: 10, override_changes: [{at: 2.3 s, override: 100}],
               stops: [{at: 1 s, duration: 0.5 s}]}

Every section is optional (what it does not give is the cell file's, or the seed's draw);
`property` and `margin` are what the falsifier found, for the reader.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from krlgen.model.cell import Cell, pydantic_findings
from krlgen.model.controllers import OPERATING_MODES
from krlgen.model.diagnostics import Finding, InputError
from krlgen.model.units import ANGLE, LENGTH, SPEED, TIME, quantity
from krlgen.model.yaml_source import load_yaml_file

FORMAT = 1  # the `scenario:` key: which layout of the file this is
SURFACES = ("black_tape", "white_pvc", "coloured_bundle")
# The longest trial a scenario may ask for: an hour of simulated time, as `--until` allows.
UNTIL_MAX_S = 3600.0


@dataclass(frozen=True)
class Scenario:
    """The inputs of one trial; None (or empty) leaves a value to the cell file or the seed."""

    seed: int = 0
    fixture_mm: tuple[float, float, float] | None = None  # the plug, in $BASE
    bend_deg: float | None = None
    bend_heading_deg: float | None = None  # the bend's plane about the vertical, from $BASE's x
    diameter_mm: float | None = None  # what hangs there
    surface: str | None = None
    start_offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # from skill.start, $BASE
    start_turn_deg: float = 0.0  # about the vertical, added to skill.start's a
    v_scan: float | None = None  # the call's V_S (m/s)
    v_feed: float | None = None  # the call's V_F (m/s)
    mode: str | None = None
    override: int | None = None  # $OV_PRO at the start (%)
    override_changes: tuple[tuple[float, int], ...] = ()  # (at s, percent)
    stops: tuple[tuple[float, float], ...] = ()  # (at s, for s)
    until_s: float = 60.0  # the trial's time limit (simulated)
    found: dict = field(default_factory=dict, compare=False)  # property, margin: for the reader

    def physical_cell(self, cell: Cell) -> Cell:
        """The cell the physical cell is built from: `cell` with what hangs there, the start
        pose the robot stands at and the operator's mode, override and stops (not validated
        again: the cable may be thicker than the aperture, as a fault's)."""
        cable = cell.cable
        changes = {}
        if self.diameter_mm is not None:
            changes["diameter"] = float(self.diameter_mm)
            if self.diameter_mm != cable.diameter:
                changes["wires"] = 1  # another object: one round surface
        if self.surface is not None:
            changes["surface"] = self.surface
        if changes:
            cable = cable.model_copy(update=changes)
        start = cell.skill.start
        dx, dy, dz = self.start_offset_mm
        if any((dx, dy, dz, self.start_turn_deg)):
            start = start.model_copy(
                update={
                    "x": start.x + dx,
                    "y": start.y + dy,
                    "z": start.z + dz,
                    "a": start.a + self.start_turn_deg,
                }
            )
        skill = cell.skill.model_copy(update={"start": start})
        operation = cell.operation
        if self.mode is not None:
            operation = operation.model_copy(update={"mode": self.mode})
        if self.override is not None:
            operation = operation.model_copy(update={"override": int(self.override)})
        return cell.model_copy(update={"cable": cable, "skill": skill, "operation": operation})

    def velocities(self, cell: Cell) -> tuple[float, float]:
        """(V_S, V_F) the skill is called with."""
        v_scan = cell.skill.v_scan if self.v_scan is None else self.v_scan
        v_feed = cell.skill.v_feed if self.v_feed is None else self.v_feed
        return v_scan, v_feed

    def operator_stops(self, cell: Cell) -> tuple[tuple[float, float], ...]:
        """(stop at, start again at) of the cell file's stops and the scenario's."""
        stops = [(s.at, s.at + s.duration) for s in cell.operation.stops]
        return tuple(stops + [(at, at + duration) for at, duration in self.stops])

    def as_data(self) -> dict:
        """The scenario as the YAML file holds it (with units)."""
        out: dict = {"scenario": FORMAT}
        out.update({k: v for k, v in self.found.items()})
        out["seed"] = self.seed
        cable: dict = {}
        if self.fixture_mm is not None:
            x, y, z = self.fixture_mm
            cable["fixture"] = {"x": _mm(x), "y": _mm(y), "z": _mm(z)}
        if self.bend_deg is not None:
            cable["bend"] = _deg(self.bend_deg)
        if self.bend_heading_deg is not None:
            cable["bend_heading"] = _deg(self.bend_heading_deg)
        if self.diameter_mm is not None:
            cable["diameter"] = _mm(self.diameter_mm)
        if self.surface is not None:
            cable["surface"] = self.surface
        if cable:
            out["cable"] = cable
        if any(self.start_offset_mm) or self.start_turn_deg:
            x, y, z = self.start_offset_mm
            out["start_offset"] = {"x": _mm(x), "y": _mm(y), "z": _mm(z)}
            out["start_offset"]["a"] = _deg(self.start_turn_deg)
        call = {}
        if self.v_scan is not None:
            call["v_scan"] = f"{self.v_scan:.4f} m/s"
        if self.v_feed is not None:
            call["v_feed"] = f"{self.v_feed:.4f} m/s"
        if call:
            out["call"] = call
        operator: dict = {}
        if self.mode is not None:
            operator["mode"] = self.mode
        if self.override is not None:
            operator["override"] = int(self.override)
        if self.override_changes:
            operator["override_changes"] = [
                {"at": f"{at:.3f} s", "override": int(p)} for at, p in self.override_changes
            ]
        if self.stops:
            operator["stops"] = [
                {"at": f"{at:.3f} s", "duration": f"{d:.3f} s"} for at, d in self.stops
            ]
        if operator:
            out["operator"] = operator
        if self.until_s != 60.0:
            out["until"] = f"{self.until_s:g} s"
        return out


def _mm(value: float) -> str:
    return f"{value:.3f} mm"  # as many decimals as a search's scenario has: it replays exactly


def _deg(value: float) -> str:
    return f"{value:.3f} deg"


# --- the file -------------------------------------------------------------------------------


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class _Point(_Section):
    x: quantity(LENGTH)
    y: quantity(LENGTH)
    z: quantity(LENGTH)


class _Cable(_Section):
    fixture: _Point | None = None
    bend: quantity(ANGLE, ge=0, le=180) = None
    bend_heading: quantity(ANGLE, ge=-360, le=360) = None
    diameter: quantity(LENGTH, gt=0, le=200) = None
    surface: Literal[SURFACES] = None  # type: ignore[valid-type]


class _Offset(_Section):
    x: quantity(LENGTH, ge=-1000, le=1000) = 0.0
    y: quantity(LENGTH, ge=-1000, le=1000) = 0.0
    z: quantity(LENGTH, ge=-1000, le=1000) = 0.0
    a: quantity(ANGLE, ge=-180, le=180) = 0.0


class _Call(_Section):
    v_scan: quantity(SPEED, ge=-100, le=100) = None
    v_feed: quantity(SPEED, ge=-100, le=100) = None


class _OverrideChange(_Section):
    at: quantity(TIME, ge=0, le=UNTIL_MAX_S)
    override: Annotated[int, Field(ge=0, le=100)]


class _Stop(_Section):
    at: quantity(TIME, ge=0, le=UNTIL_MAX_S)
    duration: quantity(TIME, gt=0, le=600) = 1.0


class _Operator(_Section):
    mode: Literal[OPERATING_MODES] = None  # type: ignore[valid-type]
    override: Annotated[int, Field(ge=0, le=100)] = None
    override_changes: list[_OverrideChange] = Field(default_factory=list)
    stops: list[_Stop] = Field(default_factory=list)


class _File(_Section):
    scenario: Literal[FORMAT]  # type: ignore[valid-type]
    property: str | None = None
    margin: str | None = None
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    cable: _Cable = _Cable()
    start_offset: _Offset = _Offset()
    call: _Call = _Call()
    operator: _Operator = _Operator()
    until: quantity(TIME, gt=0, le=UNTIL_MAX_S) = 60.0


def load_scenario(path: Path) -> Scenario:
    """The scenario in `path`; InputError naming the file, line and key of what is wrong."""
    name = str(path)
    data, lines = load_yaml_file(path)
    if not isinstance(data, dict):
        raise InputError(
            [Finding(name, 1, 1, f"must be a mapping with `scenario: {FORMAT}` and its sections")]
        )
    try:
        parsed = _File.model_validate(data)
    except ValidationError as exc:
        raise InputError(pydantic_findings(exc, name, lines)) from None
    cable, operator = parsed.cable, parsed.operator
    fixture = cable.fixture
    found = {k: v for k, v in (("property", parsed.property), ("margin", parsed.margin)) if v}
    return Scenario(
        seed=parsed.seed,
        fixture_mm=None if fixture is None else (fixture.x, fixture.y, fixture.z),
        bend_deg=cable.bend,
        bend_heading_deg=cable.bend_heading,
        diameter_mm=cable.diameter,
        surface=cable.surface,
        start_offset_mm=(parsed.start_offset.x, parsed.start_offset.y, parsed.start_offset.z),
        start_turn_deg=parsed.start_offset.a,
        v_scan=parsed.call.v_scan,
        v_feed=parsed.call.v_feed,
        mode=operator.mode,
        override=operator.override,
        override_changes=tuple((c.at, c.override) for c in operator.override_changes),
        stops=tuple((s.at, s.duration) for s in operator.stops),
        until_s=parsed.until,
        found=found,
    )


def write_scenario(path: Path, scenario: Scenario, comment: str = "") -> None:
    """`scenario` into `path` as YAML, `comment` (lines) on top."""
    import yaml

    head = "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines())
    body = yaml.safe_dump(scenario.as_data(), sort_keys=False, default_flow_style=None, width=96)
    path.write_text(head + body, encoding="utf-8")
