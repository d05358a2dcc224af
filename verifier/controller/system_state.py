"""The controller's state a program reads and writes: system variables, I/O, timers, flags.

`SystemState` is a part of `verifier.controller.krc.Controller` (which holds one and reads the
clock, the main run and the running interrupt for it): what stands behind the `$`-names, the motion
variables as cells, `$IN`/`$OUT` and their timing (a change becomes visible after the input filter
delay, at the next tick), `$TIMER`, `$TIMER_FLAG`, `$FLAG`, `$CYCFLAG`, `$ANIN`/`$ANOUT`, `PULSE`,
and the position variables computed from the main run ($POS_ACT, $POS_INT of the running
interrupt program, $POS_RET). SIGNAL aliases read and write through it.
"""

from __future__ import annotations

import bisect

from krlgen.model.controllers import ControllerProfile
from krlgen.model.frames import Frame as KFrame
from krlgen.model.robot import RobotModel
from verifier.controller.interpreter import Frame, SystemArray
from verifier.controller.interrupts import Firing
from verifier.controller.kinematics import status_turn, tcp_pose
from verifier.controller.storage import Cell, CellRef, ReadOnly, Ref, Signal
from verifier.controller.values import (
    EnumValue,
    KrlRuntimeError,
    KrlType,
    default_value,
    frame_of,
    frame_value,
    string_of,
)
from verifier.krl import ast


class SystemState:
    """System variables and I/O of one controller, with their state. `controller` gives the
    simulated time, the main run (positions), the running interrupt ($POS_INT), the event log
    and the interpreter (cyclic flags)."""

    def __init__(self, controller, program, facts: ControllerProfile, model: RobotModel):
        self.controller = controller
        self.program = program
        self.facts = facts
        self.model = model
        # Element 0 of each list is unused: KRL counts from 1.
        self.inputs_seen = [False] * (facts.inputs + 1)
        self._changes: dict[int, list[tuple[float, bool]]] = {}
        self.outputs = [False] * (facts.outputs + 1)
        self.timers = [0] * (facts.timers + 1)
        self.timer_stopped = [True] * (facts.timers + 1)
        self.flags = [False] * (facts.flags + 1)
        self.cycflags = [False] * (facts.cyclic_flags + 1)
        self._cycflag_exprs: dict[int, tuple[ast.Expr, Frame]] = {}
        self.analog_in = [0.0] * (facts.analog_inputs + 1)
        self.analog_out = [0.0] * (facts.analog_outputs + 1)
        self.pulses: list[tuple[float, Ref, object]] = []
        self.variables, self._read_only_cells = self.initial_variables()
        self._live_refs = self._make_live_refs()
        self._signal_refs: dict[int, Ref] = {}  # id(Signal) -> its checked reference
        self.position_reading = "program"
        # The frames of the last motion planned into the main run (the cold start's at first).
        self.motion_frames: tuple[KFrame, KFrame] = self.frames()
        # The KR C1's message structure, looked at every cycle (None where the profile has none).
        self._msg_t: Cell | None = self.variables.get("$MSG_T")

    def initial_variables(self) -> tuple[dict[str, Cell], dict[str, Cell]]:
        """The system variables held as cells, with their values after a cold start: those a
        program may write, and the read-only ones."""
        types = self.program.types

        def cell(name: str, type_name: str, value, dims: tuple[int, ...] = ()) -> Cell:
            c = Cell(name, KrlType(type_name, dims), default_value(KrlType(type_name, dims), types))
            CellRef(c, types).set(value)
            return c

        null = frame_value(KFrame())
        cells = {
            # The values BAS(#INITMOV) sets from $CONFIG's defaults (KSS 8's $CONFIG.DAT).
            "$VEL": cell("$VEL", "CP", {"CP": 2.0, "ORI1": 200.0, "ORI2": 200.0}),
            "$ACC": cell("$ACC", "CP", {"CP": 2.3, "ORI1": 100.0, "ORI2": 100.0}),
            "$APO": cell("$APO", "CONT", {"CVEL": 100, "CPTP": 50, "CDIS": 3.0, "CORI": 5.0}),
            "$VEL_AXIS": cell("$VEL_AXIS", "REAL", [100.0] * 6, (6,)),
            "$ACC_AXIS": cell("$ACC_AXIS", "REAL", [100.0] * 6, (6,)),
            "$ADVANCE": cell("$ADVANCE", "INT", 3),
            "$BASE": cell("$BASE", "FRAME", null),
            "$TOOL": cell("$TOOL", "FRAME", null),
            "$ORI_TYPE": cell("$ORI_TYPE", "ORI_TYPE", EnumValue("VAR")),
            "$CIRC_TYPE": cell("$CIRC_TYPE", "CIRC_TYPE", EnumValue("BASE")),
            "$OV_PRO": cell("$OV_PRO", "INT", 100),
            "$NEARPATHTOL": cell("$NEARPATHTOL", "REAL", 200.0),
        }
        if self.facts.has_system_variable("$MSG_T"):
            cells["$MSG_T"] = cell(
                "$MSG_T",
                "MSG_T",
                {
                    "VALID": False,
                    "RELEASE": False,
                    "TYP": EnumValue("NOTIFY"),
                    "PARAM_TYP": EnumValue("VALUE"),
                    "ANSWER": 0,
                },
            )
        read_only = {
            "$NULLFRAME": cell("$NULLFRAME", "FRAME", null),
            "$WORLD": cell("$WORLD", "FRAME", null),
            "$ROBROOT": cell("$ROBROOT", "FRAME", null),
            "$STOPMESS": cell("$STOPMESS", "BOOL", False),
            "$POWER_FAIL": cell("$POWER_FAIL", "BOOL", False),
            "$MODE_OP": cell("$MODE_OP", "MODE_OP", EnumValue("AUT")),
        }
        return cells, read_only

    def take_message(self) -> dict | None:
        """The message a program sent with $MSG_T.VALID=TRUE since the last cycle, as the
        message window shows it ({"type", "module", "text"}), or None. The controller takes it
        and sets VALID back to FALSE, so the program may send the next one (assumed: [M],
        docs/model-assumptions.md, "Messages")."""
        cell = self._msg_t
        if cell is None or cell.value["VALID"] is not True:
            return None
        value = cell.value
        cell.value = {**value, "VALID": False}
        typ = value["TYP"]
        parts = [string_of(value["KEY"]), string_of(value["PARAM"])]
        return {
            "type": typ.name if isinstance(typ, EnumValue) else str(typ),
            "module": string_of(value["MODUL"]),
            "text": " ".join(p for p in parts if p.strip()),
        }

    def set_operation(self, mode: str, override: int) -> None:
        """The operating mode ($MODE_OP: T1, T2, AUT, EX) and the program override ($OV_PRO, %)
        the operator chose before the start."""
        self._read_only_cells["$MODE_OP"].value = EnumValue(mode)
        self.variables["$OV_PRO"].value = int(override)

    @property
    def override(self) -> float:
        """$OV_PRO as a share (0..1)."""
        return self.variables["$OV_PRO"].value / 100.0

    def system_ref(self, name: str) -> Ref | None:
        cell = self.variables.get(name)
        types = self.program.types
        if cell is not None:
            if name == "$OV_PRO":
                return _Percent(cell, types)
            return CellRef(cell, types)
        cell = self._read_only_cells.get(name)
        if cell is not None:
            return ReadOnly(CellRef(cell, types), name)
        return self._live_refs.get(name)

    def _make_live_refs(self) -> dict[str, Ref]:
        """The system variables read live from the controller's state: the I/O, timer and flag
        arrays and the positions. Made once: interrupt conditions read them every tick."""
        refs: dict[str, Ref] = {}
        arrays = {
            "$IN": ("BOOL", self._input, None),
            "$OUT": ("BOOL", lambda i: self.outputs[i], self._set_output),
            "$TIMER": ("INT", lambda i: self.timers[i], self._set_timer),
            "$TIMER_STOP": ("BOOL", lambda i: self.timer_stopped[i], self._stop_timer),
            "$TIMER_FLAG": ("BOOL", lambda i: self.timers[i] >= 0, None),
            "$FLAG": ("BOOL", lambda i: self.flags[i], self._set_flag),
            "$CYCFLAG": ("BOOL", lambda i: self.cycflags[i], None),
            "$ANIN": ("REAL", lambda i: self.analog_in[i], None),
            "$ANOUT": ("REAL", lambda i: self.analog_out[i], self._set_analog_out),
        }
        for name, (type_name, getter, setter) in arrays.items():
            size = self.facts.array_size(name)
            refs[name] = SystemArray(name, KrlType(type_name, (size,)), getter, setter)
        positions = {
            "$POS_ACT": lambda: self.pose_value(self.controller.main_run.axes),
            "$AXIS_ACT": lambda: _axis_value(self.controller.main_run.axes),
            "$POS_INT": lambda: self._firing().pose,
            "$AXIS_INT": lambda: _axis_value(self._firing().axes),
            "$POS_RET": lambda: self.pose_value(self._ret_axes()),
            "$AXIS_RET": lambda: _axis_value(self._ret_axes()),
        }
        for name, value in positions.items():
            type_name = "E6POS" if name.startswith("$POS") else "E6AXIS"
            refs[name] = ReadOnly(_Computed(value, KrlType(type_name)), name)
        return refs

    def _firing(self) -> Firing:
        thread = self.controller.current
        if thread is None or thread.firing is None:
            raise KrlRuntimeError("$POS_INT value invalid: only an interrupt program has it", 1422)
        return thread.firing

    def _ret_axes(self) -> tuple[float, ...]:
        axes = self.controller.main_run.axis_ret
        if axes is None:
            raise KrlRuntimeError("$POS_RET value invalid: the robot has not left its path", 1422)
        return tuple(axes)

    def pose_value(self, axes) -> dict:
        base, tool = self.position_frames()
        pose = tcp_pose(self.model, axes, base, tool)
        value = frame_value(pose)
        value["S"], value["T"] = status_turn(self.model, axes)
        value.update({f"E{i}": 0.0 for i in range(1, 7)})
        return value

    def frames(self) -> tuple[KFrame, KFrame]:
        return frame_of(self.variables["$BASE"].value), frame_of(self.variables["$TOOL"].value)

    def position_frames(self) -> tuple[KFrame, KFrame]:
        """The $BASE and $TOOL that $POS_ACT, $POS_INT and $POS_RET are expressed in. KUKA's
        documents do not say whether those are the frames the program wrote last or the frames
        of the motion the main run executes; krlgen assumes the first (`position_reading`
        "program"), and can run the second ("motion") to show that a program does not depend
        on it (docs/model-assumptions.md, "Positions after a frame change")."""
        if self.position_reading == "motion":
            return self.motion_frames
        return self.frames()

    def signal_ref(self, signal: Signal) -> Ref:
        """The I/O a SIGNAL names; its numbers are checked against the profile on first use."""
        ref = self._signal_refs.get(id(signal))
        if ref is None:
            for index in (signal.first, signal.last):
                self._live_refs[signal.array].at(index)  # the array's own range check
            ref = self._signal_refs[id(signal)] = _SignalRef(self, signal)
        return ref

    def stops_advance(self, name: str, frame: Frame) -> bool:
        key = name.upper()
        if key in self.facts.advance_stop_variables:
            return True
        module = frame.module
        return (
            key in module.signals or key in self.program.global_signals or key in module.imports
        ) and key not in frame.cells

    # ------------------------------------------------------------------ I/O and time

    def set_input(self, index: int, value: bool, at_s: float | None = None) -> None:
        """The physical input `index` changes to `value` at `at_s` (default: now)."""
        if not 1 <= index <= self.facts.inputs:
            raise KrlRuntimeError(f"$IN[{index}] does not exist on profile {self.facts.name}")
        if index > self.facts.wired_inputs:
            raise KrlRuntimeError(
                f"$IN[{index}] is the controller's own input on profile {self.facts.name}, not one "
                f"a device can drive (1..{self.facts.wired_inputs})"
            )
        changes = self._changes.setdefault(index, [])
        bisect.insort(
            changes,
            (
                (self.controller.time_s if at_s is None else at_s) + self.controller.input_delay_s,
                bool(value),
            ),
        )

    def physical_input(self, index: int) -> bool:
        """The value the input `index` has (or will have) after the changes given so far."""
        changes = self._changes.get(index)
        return changes[-1][1] if changes else self.inputs_seen[index]

    def _input(self, index: int) -> bool:
        return self.inputs_seen[index]

    def sample_inputs(self) -> None:
        # The inputs as the tick's evaluation of the interrupt conditions sees them: a change
        # and its reversal between two ticks leave the level as it was, so a pulse shorter than
        # a tick can fire no interrupt (assumed: no edge latch; docs/model-assumptions.md).
        for index, changes in self._changes.items():
            while changes and changes[0][0] <= self.controller.time_s + 1e-12:
                _, value = changes.pop(0)
                if self.inputs_seen[index] != value:
                    self.inputs_seen[index] = value
                    self.controller.events.append(
                        {
                            "t": round(self.controller.time_s, 6),
                            "kind": "input",
                            "index": index,
                            "value": value,
                        }
                    )

    def _set_output(self, index: int, value) -> None:
        if not isinstance(value, bool):
            raise KrlRuntimeError(f"$OUT[{index}] takes a BOOL")
        if self.outputs[index] != value:
            self.outputs[index] = value
            self.controller.events.append(
                {
                    "t": round(self.controller.time_s, 6),
                    "kind": "output",
                    "index": index,
                    "value": value,
                }
            )

    def _set_timer(self, index: int, value) -> None:
        self.timers[index] = int(value)

    def _stop_timer(self, index: int, value) -> None:
        self.timer_stopped[index] = bool(value)

    def _set_flag(self, index: int, value) -> None:
        self.flags[index] = bool(value)

    def _set_analog_out(self, index: int, value) -> None:
        if not -1.0 <= float(value) <= 1.0:
            raise KrlRuntimeError(f"$ANOUT[{index}] takes -1.0 .. 1.0, not {value}")
        self.analog_out[index] = float(value)

    def define_cycflag(self, index: int, expr: ast.Expr, frame: Frame) -> None:
        if not 1 <= index <= self.facts.cyclic_flags:
            raise KrlRuntimeError(f"Array index inadmissible: $CYCFLAG[{index}]", 1409)
        self._cycflag_exprs[index] = (expr, frame)
        self.update_cycflags()

    def update_cycflags(self) -> None:
        for index, (expr, frame) in self._cycflag_exprs.items():
            value = self.controller.interp.eval(expr, frame)
            if not isinstance(value, bool):
                raise KrlRuntimeError(f"$CYCFLAG[{index}] needs a BOOL expression")
            self.cycflags[index] = value

    def pulse(self, ref: Ref, level, seconds) -> None:
        ref.set(level)
        self.pulses.append((self.controller.time_s + float(seconds), ref, not level))

    def advance(self, step_ms: int) -> None:
        """One tick has passed (the controller's clock is on already): timers, due pulses."""
        for i in range(1, len(self.timers)):
            if not self.timer_stopped[i]:
                self.timers[i] += step_ms
        for due in [p for p in self.pulses if p[0] <= self.controller.time_s + 1e-9]:
            self.pulses.remove(due)
            due[1].set(due[2])


class _Percent(CellRef):
    """$OV_PRO: an INT the program may write, 0..100 (the controller refuses other values)."""

    def set(self, value) -> None:
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 100:
            raise KrlRuntimeError(f"{self.cell.name}={value}: the override is 0..100 %")
        super().set(value)


class _Computed(Ref):
    def __init__(self, getter, t: KrlType):
        self.getter = getter
        self.type = t

    def get(self):
        return self.getter()


class _SignalRef(Ref):
    def __init__(self, controller: SystemState, signal: Signal):
        self.c = controller
        self.signal = signal
        self.type = KrlType("BOOL" if signal.first == signal.last else "INT")

    def _read(self, i: int) -> bool:
        return self.c.inputs_seen[i] if self.signal.array == "$IN" else self.c.outputs[i]

    def get(self):
        s = self.signal
        if s.first == s.last:
            return self._read(s.first)
        return sum(1 << n for n, i in enumerate(range(s.first, s.last + 1)) if self._read(i))

    def set(self, value) -> None:
        s = self.signal
        if s.array != "$OUT":
            raise KrlRuntimeError(f"{s.name} is an input signal ($IN) and write-protected", 1421)
        if s.first == s.last:
            self.c._set_output(s.first, value)
        else:
            for n, i in enumerate(range(s.first, s.last + 1)):
                self.c._set_output(i, bool(int(value) >> n & 1))


def _axis_value(axes) -> dict:
    value = {f"A{i + 1}": float(a) for i, a in enumerate(axes)}
    value.update({f"E{i}": 0.0 for i in range(1, 7)})
    return value
