"""The envelope of a cell as a search space: every way the real cell may differ from the nominal
one (the cell file's `gallows.fixture_tolerance` and `envelope` section), each a coordinate of the
unit cube, and a point of the cube as the scenario of one trial (verifier.trial.scenario).

`krlgen falsify` searches this cube (verifier.experiments.falsify): an optimiser proposes points
in [0, 1]^n, `Space.scenario` turns each into a trial's inputs. A coordinate that the cell does
not let vary (a tolerance of 0, one mode) is no dimension at all. The operator's actions are
times within the trial: a change's or a stop's time is its share of the trial's expected length
at the override it starts with (`horizon_s`), so that a search at 10 % reaches the whole trial
as at 100 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from krlgen.model.cell import Cell
from krlgen.model.robot import MODELS
from verifier.trial.scenario import UNTIL_MAX_S, Scenario

# The lowest V_S and V_F the envelope draws when the cell file gives none: slower calls only
# take longer (the scan at 0.05 m/s runs 6 s a line).
V_SCAN_LOWEST = 0.05
V_FEED_LOWEST = 0.02
# The operator's horizon is the nominal trial's length times this: room for a trial that rescans
# or retries, without putting most of the operator's moments after a short trial's end.
HORIZON_SPARE = 1.25


@dataclass(frozen=True)
class Dimension:
    """One coordinate of the cube: `name`, its range [low, high] in its own unit, the nominal
    value (None: none, as the bend's heading, which the seed draws uniformly)."""

    name: str
    low: float
    high: float
    unit: str
    nominal: float | None
    whole: bool = False  # rounded to a whole number (the override, a mode's index)

    def value(self, u: float) -> float:
        v = self.low + float(np.clip(u, 0.0, 1.0)) * (self.high - self.low)
        return float(round(v)) if self.whole else v

    def share(self, value: float) -> float:
        """The coordinate in [0, 1] of `value`."""
        if self.high == self.low:
            return 0.0
        return float(np.clip((value - self.low) / (self.high - self.low), 0.0, 1.0))


@dataclass(frozen=True)
class Hanging:
    """Something that may hang at the fixture: the cable form or an object of the envelope."""

    name: str
    diameter: tuple[float, float]
    surface: str


class Space:
    """The envelope of `cell` as the unit cube; `nominal_s` is the nominal trial's length (s,
    at 100 %), which sets the operator's horizon."""

    def __init__(self, cell: Cell, nominal_s: float = 10.0):
        # nominal_s: the nominal trial's length at 100 % (Falsifier measures it first)
        self.cell = cell
        self.nominal_s = nominal_s
        env = cell.envelope
        f, tol = cell.gallows.fixture, cell.gallows.fixture_tolerance
        c = cell.cable
        dims: list[Dimension] = []

        def add(name, low, high, unit, nominal, whole=False):
            if high > low:
                dims.append(Dimension(name, float(low), float(high), unit, nominal, whole))

        for axis, centre, t in (("x", f.x, tol.x), ("y", f.y, tol.y), ("z", f.z, tol.z)):
            add(f"fixture.{axis}", centre - t, centre + t, "mm", centre)
        bend = env.bend or [
            max(0.0, c.rest_bend - c.bend_uncertainty),
            c.rest_bend + c.bend_uncertainty,
        ]
        add("bend", bend[0], bend[1], "deg", float(np.clip(c.rest_bend, bend[0], bend[1])))
        add("bend_heading", 0.0, 360.0, "deg", None)
        diameter = env.cable_diameter or [c.diameter, c.diameter]
        self.hanging = [Hanging(f"cable form {c.form}", tuple(diameter), c.surface)]
        self.hanging += [Hanging(o.name, tuple(o.diameter), o.surface) for o in env.objects]
        add("hanging", 0, len(self.hanging) - 1, "", 0, whole=True)
        if any(h.diameter[1] > h.diameter[0] for h in self.hanging):
            dims.append(Dimension("diameter", 0.0, 1.0, "share", None))
        st = env.start_tolerance
        for axis, t, unit in (
            ("x", st.x, "mm"),
            ("y", st.y, "mm"),
            ("z", st.z, "mm"),
            ("a", st.a, "deg"),
        ):
            add(f"start.{axis}", -t, t, unit, 0.0)
        v_max = MODELS[cell.robot.model].v_path_max
        v_scan = env.v_scan or [min(cell.skill.v_scan, V_SCAN_LOWEST), v_max]
        add("v_scan", v_scan[0], v_scan[1], "m/s", float(np.clip(cell.skill.v_scan, *v_scan)))
        v_feed = env.v_feed or [min(cell.skill.v_feed, V_FEED_LOWEST), cell.v_feed_max]
        add("v_feed", v_feed[0], v_feed[1], "m/s", float(np.clip(cell.skill.v_feed, *v_feed)))
        op = env.operator
        self.modes = list(op.modes)
        # The cell file's mode where the envelope allows it, else the envelope's first.
        mode = cell.operation.mode
        self._nominal_mode = self.modes.index(mode) if mode in self.modes else 0
        add("mode", 0, len(self.modes) - 1, "", self._nominal_mode, whole=True)
        lo, hi = op.override
        add("override", lo, hi, "%", float(np.clip(cell.operation.override, lo, hi)), whole=True)
        self.fixed_override = lo if lo == hi else None
        to = op.change_to or (lo, hi)
        for k in range(op.override_changes):
            add(f"override_change{k}.at", 0.0, 1.0, "share", None)
            add(f"override_change{k}.to", to[0], to[1], "%", None, whole=True)
        self.stop_duration = tuple(op.stop_duration)
        for k in range(op.stops):
            add(f"stop{k}.at", 0.0, 1.0, "share", None)
            add(f"stop{k}.for", *self.stop_duration, "s", None)
        self.dims = dims
        self.index = {d.name: n for n, d in enumerate(dims)}

    @property
    def n(self) -> int:
        return len(self.dims)

    def _get(self, u: np.ndarray, name: str, default=None):
        n = self.index.get(name)
        return default if n is None else self.dims[n].value(u[n])

    def horizon_s(self, override: float, mode: str) -> float:
        """The trial's expected length at `override` (s): the nominal trial's at 100 %, its
        motions taking 100/override as long (its waits do not, so this is an upper bound), and a
        quarter more for a trial that rescans. T1's 250 mm/s slows only the moves between the
        scans (`mode` is for a cell whose moves are faster)."""
        slow = 100.0 / max(override, 1.0)
        return min(UNTIL_MAX_S / 2, HORIZON_SPARE * self.nominal_s * slow)

    def measured(self, cycle_s: float, override: float) -> None:
        """The nominal trial took `cycle_s` at `override`: the operator's horizon follows."""
        self.nominal_s = cycle_s * max(override, 1.0) / 100.0

    def shrinkable(self, left_out: frozenset[str]) -> list:
        """What shrinking tries to put back, in its order: each operator's action still in
        ("override_change0", "stop0": to leave out), then each coordinate with a nominal value
        (its number), the cable's and the start's before the plug's."""
        actions = [f"override_change{k}" for k in range(self._count("override_change"))]
        actions += [f"stop{k}" for k in range(self._count("stop"))]
        order = ["mode", "override", "v_scan", "v_feed", "start.x", "start.y", "start.z"]
        order += ["start.a", "hanging", "diameter", "bend", "fixture.x", "fixture.y", "fixture.z"]
        numbers = [self.index[n] for n in order if n in self.index]
        return [a for a in actions if a not in left_out] + numbers

    def _count(self, action: str) -> int:
        k = 0
        while f"{action}{k}.at" in self.index:
            k += 1
        return k

    def scenario(self, u, seed: int, without: frozenset[str] = frozenset()) -> Scenario:
        """The trial at point `u` of the cube, its remaining draws (B1's pulses and noise) by
        `seed`; the operator's actions named in `without` ("override_change0", "stop1") left
        out."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        cell = self.cell
        f = cell.gallows.fixture
        fixture = (
            self._get(u, "fixture.x", f.x),
            self._get(u, "fixture.y", f.y),
            self._get(u, "fixture.z", f.z),
        )
        hanging = self.hanging[int(self._get(u, "hanging", 0))]
        share = self._get(u, "diameter", 0.0)
        diameter = hanging.diameter[0] + share * (hanging.diameter[1] - hanging.diameter[0])
        mode = self.modes[int(self._get(u, "mode", self._nominal_mode))]
        override = int(self._get(u, "override", self.fixed_override or cell.operation.override))
        horizon = self.horizon_s(override, mode)
        changes, stops = [], []
        k = 0
        while f"override_change{k}.at" in self.index:
            if f"override_change{k}" not in without:
                at = self._get(u, f"override_change{k}.at") * horizon
                changes.append((round(at, 3), int(self._get(u, f"override_change{k}.to"))))
            k += 1
        k = 0
        while f"stop{k}.at" in self.index:
            if f"stop{k}" not in without:
                at = self._get(u, f"stop{k}.at") * horizon
                stops.append((round(at, 3), round(self._get(u, f"stop{k}.for"), 3)))
            k += 1
        slowest = min([override, *(p for _, p in changes)])
        until = min(UNTIL_MAX_S, max(60.0, 4 * self.horizon_s(max(slowest, 1), mode)))
        until += sum(d for _, d in stops)
        return Scenario(
            seed=seed,
            fixture_mm=tuple(round(v, 3) for v in fixture),
            bend_deg=round(self._get(u, "bend", cell.cable.rest_bend), 3),
            bend_heading_deg=round(self._get(u, "bend_heading", 0.0), 3),
            diameter_mm=round(diameter, 3),
            surface=hanging.surface,
            start_offset_mm=(
                round(self._get(u, "start.x", 0.0), 3),
                round(self._get(u, "start.y", 0.0), 3),
                round(self._get(u, "start.z", 0.0), 3),
            ),
            start_turn_deg=round(self._get(u, "start.a", 0.0), 3),
            v_scan=round(self._get(u, "v_scan", cell.skill.v_scan), 4),
            v_feed=round(self._get(u, "v_feed", cell.skill.v_feed), 4),
            mode=mode,
            override=override,
            override_changes=tuple(changes),
            stops=tuple(stops),
            until_s=min(UNTIL_MAX_S, math.ceil(until)),
        )

    def nominal(self, heading_u: float = 0.5) -> np.ndarray:
        """The nominal cell's point: every coordinate at its nominal value, none of the
        operator's actions (a change to the same override, a stop past the trial's end)."""
        u = np.zeros(self.n)
        for n, d in enumerate(self.dims):
            if d.nominal is not None:
                u[n] = d.share(d.nominal)
            elif d.name == "bend_heading":
                u[n] = heading_u
            elif d.name == "diameter":
                u[n] = self._nominal_diameter_share()
            elif d.name.endswith(".at"):
                u[n] = 1.0
            elif d.name.startswith("override_change") and d.name.endswith(".to"):
                u[n] = d.share(self.cell.operation.override)
            elif d.name.endswith(".for"):
                u[n] = 0.0
        return u

    def _nominal_diameter_share(self) -> float:
        lo, hi = self.hanging[0].diameter
        return (
            0.0 if hi == lo else float(np.clip((self.cell.cable.diameter - lo) / (hi - lo), 0, 1))
        )

    def describe(self) -> list[str]:
        """One line per dimension: its name and range, for the command's notes."""
        lines = []
        for d in self.dims:
            unit = f" {d.unit}" if d.unit not in ("", "share") else ""
            if d.name == "hanging":
                lines.append("hanging: " + ", ".join(h.name for h in self.hanging))
            elif d.name == "mode":
                lines.append("mode: " + ", ".join(self.modes))
            elif d.name == "diameter":
                ranges = [f"{lo:g}..{hi:g} mm" for lo, hi in (h.diameter for h in self.hanging)]
                lines.append("diameter: " + ", ".join(ranges))
            elif d.name.endswith(".at"):
                lines.append(f"{d.name}: any moment of the run")
            else:
                lines.append(f"{d.name}: {d.low:g}..{d.high:g}{unit}")
        return lines
