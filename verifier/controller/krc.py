"""The KR C1 controller model: 12 ms IPO ticks, inputs and outputs, timers, interrupts, the
advance run (the interpreter's threads) and the main run (`verifier.controller.motion.MainRun`).

Per tick: the inputs the controller sees are updated (a change becomes visible after the input
filter delay, at the next tick: together 0..14 ms on the KR C1), timers advance, the conditions of
the active interrupts are evaluated and rising edges latch $POS_INT, pending interrupts start their
handlers at the advance-run position, the interpreter runs until it has to wait, and the main run
interpolates one step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from krlgen.model.controllers import OPERATING_MODES, PROFILES
from krlgen.model.robot import KR15, RobotModel
from verifier.controller.interpreter import TIME_SLICE, Frame, Interpreter, Resume, Wait
from verifier.controller.interrupts import Firing, Interrupts
from verifier.controller.kinematics import KinematicsError
from verifier.controller.motion import MainRun
from verifier.controller.motion_statements import MotionStatements
from verifier.controller.storage import Program, Ref, Signal
from verifier.controller.system_state import SystemState
from verifier.controller.values import UNSET, EnumValue, KrlRuntimeError, KrlType, string_of
from verifier.krl import ast
from verifier.krl.program_tree import ProgramTree

# How much the interpreter runs per interpolation cycle (statements and loop turns) before the
# next cycle: its speed, which no data sheet gives. 1,000 per 12 ms (about 80,000 statements/s)
# is an order of magnitude for a KR C1; anything from 100 to 10,000 is plausible. Only a program
# that computes for long without waiting sees it: the skill runs at most a few dozen statements
# per cycle (docs/model-assumptions.md).
WORK_PER_TICK = 1_000

HOME = (0.0, -90.0, 90.0, 0.0, 0.0, 0.0)

__all__ = ["HOME", "Controller", "RunResult"]


@dataclass
class Thread:
    """The main program, or one running interrupt handler, with its frames."""

    gen: object
    frames: list = field(default_factory=list)
    wait: Wait | None = None
    firing: Firing | None = None
    pending_throw: BaseException | None = None

    @property
    def priority(self) -> int | None:
        return self.firing.declared.number if self.firing else None


@dataclass
class RunResult:
    status: str  # ok | error
    error: KrlRuntimeError | None
    time_s: float
    events: list[dict]
    trace: list[dict]


class Controller:
    """One robot controller running one program of a tree."""

    def __init__(
        self,
        tree: ProgramTree,
        model: RobotModel = KR15,
        profile: str = "krc1",
        axes: tuple[float, ...] = HOME,
        tick_s: float | None = None,
        input_delay_s: float | None = None,
        work_per_tick: int = WORK_PER_TICK,
        trace: bool = False,
        coverage: bool = False,
        mode: str = "AUT",
        override: int = 100,
        operator_stops: tuple[tuple[float, float], ...] = (),
        override_changes: tuple[tuple[float, int], ...] = (),
        position_reading: str = "program",
    ):
        if mode not in OPERATING_MODES:
            raise ValueError(f"operating mode {mode!r}: one of {', '.join(OPERATING_MODES)}")
        if not 0 <= override <= 100:
            raise ValueError(f"override {override}: 0..100 %")
        self.model = model
        self.profile = profile
        self.facts = PROFILES[profile]
        # The profile's cycle and input filter, unless a test or the cell file says otherwise.
        self.tick_s = self.facts.ipo_tick_s if tick_s is None else tick_s
        self.input_delay_s = self.facts.input_filter_s if input_delay_s is None else input_delay_s
        self.work_per_tick = work_per_tick
        # Since when the program has only computed (every tick's share used up, no wait for
        # motion, time or an input): None while it waits for something.
        self.computing_since: float | None = None
        self.max_call_depth = self.facts.call_depth_max
        self.time_s = 0.0
        self.events: list[dict] = []
        self.trace_lines: list[dict] | None = [] if trace else None
        # (file, line) -> how often its statement ran; None keeps the tick cost unchanged.
        self.lines_run: dict[tuple[str, int], int] | None = {} if coverage else None
        self.tick_hooks: list[Callable[[Controller], None]] = []
        self.messages_sent = 0  # SET_KRLMSG handles given out
        self.program = Program(tree)
        self.interp = Interpreter(self.program, self)
        self.interrupts = Interrupts(self._evaluate_condition, self._latch, self.facts)
        self.main_run = MainRun(model, tuple(axes), self.tick_s)
        self.system = SystemState(self, self.program, self.facts, model)
        if position_reading not in ("program", "motion"):
            raise ValueError(f"position reading {position_reading!r}: program or motion")
        self.system.position_reading = position_reading
        self.threads: list[Thread] = []
        self.current: Thread | None = None
        self.last_statement: tuple[str, int, int] | None = None  # file, line, column
        self.motions = MotionStatements(self, tuple(axes))
        self.mode = mode
        self.system.set_operation(mode, override)
        self.main_run.t1 = mode == "T1"
        self.main_run.rate = self.main_run.rate_goal = override / 100.0  # set before the start
        # The operator's stops: (stop at, start again at) in seconds of simulated time; while
        # stopped the robot brakes on its path and the program holds (docs/model-assumptions.md).
        self.operator_stops = tuple(sorted(operator_stops))
        self.operator_stopped = False
        # The operator's override keys: (at, percent), $OV_PRO set to percent at that time, as
        # the pendant's keys set it while the program runs (the path clock ramps to it).
        for at, percent in override_changes:
            if not 0 <= percent <= 100:
                raise ValueError(f"override {percent} at {at:g} s: 0..100 %")
        self.override_changes = tuple(sorted(override_changes))

    # ------------------------------------------------------------------ I/O, for the cell

    @property
    def outputs(self) -> list[bool]:
        """$OUT as the cell sees it (index 1..)."""
        return self.system.outputs

    def set_input(self, index: int, value: bool, at_s: float | None = None) -> None:
        """The physical input `index` changes to `value` at `at_s` (default: now)."""
        self.system.set_input(index, value, at_s)

    def physical_input(self, index: int) -> bool:
        """The value the input `index` has (or will have) after the changes given so far."""
        return self.system.physical_input(index)

    # ------------------------------------------------------------------ system state (Machine)

    def system_ref(self, name: str) -> Ref | None:
        return self.system.system_ref(name)

    def signal_ref(self, signal: Signal) -> Ref:
        return self.system.signal_ref(signal)

    def stops_advance(self, name: str, frame: Frame) -> bool:
        return self.system.stops_advance(name, frame)

    def define_cycflag(self, index: int, expr: ast.Expr, frame: Frame) -> None:
        self.system.define_cycflag(index, expr, frame)

    def pulse(self, ref: Ref, level, seconds) -> None:
        self.system.pulse(ref, level, seconds)

    # ------------------------------------------------------------------ motion (Machine)

    def motion(self, stmt: ast.Motion, frame: Frame):
        return self.motions.motion(stmt, frame)

    def trigger(
        self, distance: int, delay_s: float, action: ast.Statement, priority, frame: Frame
    ) -> None:
        self.motions.trigger(distance, delay_s, action, priority, frame)

    # ------------------------------------------------------------------ interrupts

    def _evaluate_condition(self, expr: ast.Expr, frame: Frame):
        return self.interp.eval(expr, frame)

    def _latch(self, declared) -> Firing:
        axes = tuple(self.main_run.axes)
        firing = Firing(declared, self.time_s, axes, self.system.pose_value(axes))
        self.events.append(
            {"t": round(self.time_s, 6), "kind": "interrupt", "number": declared.number}
        )
        return firing

    def enter(self, frame: Frame) -> None:
        self.current.frames.append(frame)

    def leave(self, frame: Frame) -> None:
        frame.alive = False
        thread = self.current
        if thread is not None and thread.frames and thread.frames[-1] is frame:
            thread.frames.pop()
        self.interrupts.frame_left(frame)

    def _start_handler(self, firing: Firing) -> None:
        declared = firing.declared
        caller = declared.frame
        target = self.interp.routine(declared.handler.name, caller)
        if target is None:
            raise KrlRuntimeError(
                f"interrupt {declared.number}: handler {declared.handler.name} does not exist"
            )
        below = self.threads[-1]
        depth = below.frames[-1].depth if below.frames else 0
        pseudo = Frame(caller.routine, caller.module, cells=caller.cells, depth=depth)
        thread = Thread(gen=None, firing=firing)
        self.threads.append(thread)
        self.current = thread
        thread.gen = self.interp.call(target, declared.handler, pseudo, is_handler=True)

    # ------------------------------------------------------------------ motion

    def advance_stop(self, frame: Frame) -> Wait:
        thread = self.current
        if thread is not None and thread.firing is not None:
            # An interrupt or trigger program plans no motion of its own: its advance-run stops
            # do not wait for the interrupted motion, only for a BRAKE to end (assumed).
            return Wait("advance-run stop", lambda: not self.main_run.braking)
        return Wait("advance-run stop", lambda: self.main_run.at_rest)

    def brake(self, mode: str, frame: Frame):
        if self.current.firing is None:
            raise KrlRuntimeError(
                "Instruction inadmissible: BRAKE outside an interrupt program", 1425
            )
        if mode == "FF" and not self.facts.has_statement("BRAKE FF"):
            raise KrlRuntimeError(f"BRAKE FF does not exist on profile {self.profile}")
        if self.main_run.moving:
            self.main_run.brake(fast=mode in ("F", "FF"))
            self.events.append(
                {"t": round(self.time_s, 6), "kind": "brake", "mode": mode or "normal"}
            )
            yield Wait("BRAKE", lambda: not self.main_run.moving)

    def resume(self, frame: Frame):
        thread = self.current
        if thread.firing is None:
            raise KrlRuntimeError(
                "Instruction inadmissible: RESUME outside an interrupt program", 1425
            )
        declaring = thread.firing.declared.frame
        holder = next((t for t in self.threads[:-1] if declaring in t.frames), None)
        if holder is None or not declaring.alive:
            raise KrlRuntimeError(
                f"RESUME: the routine that declared interrupt "
                f"{thread.firing.declared.number} has returned already"
            )
        if holder.frames[-1] is declaring:
            raise KrlRuntimeError(
                "Impermissible program structure for RESUME: the advance run is "
                f"already back in {declaring.routine.name}, which declared "
                f"interrupt {thread.firing.declared.number}"
            )
        if self.main_run.moving:  # RESUME without BRAKE: stop on the path first (an assumption)
            self.main_run.brake(fast=False)
            yield Wait("RESUME", lambda: not self.main_run.moving)
        raise Resume(declaring)

    def resumed(self, frame: Frame) -> None:
        """The declaring frame caught the unwinding: drop the motion its callees had planned."""
        self.main_run.discard(
            lambda b: b.tag is not None and b.tag[0].alive and b.tag[0].depth <= frame.depth
        )
        self.motions.planned_axes = tuple(self.main_run.axes)
        self.events.append(
            {"t": round(self.time_s, 6), "kind": "resume", "routine": frame.routine.name.upper()}
        )

    def _handle_resume(self, resume: Resume) -> None:
        """End the handler threads above the one the declaring routine runs in, and throw the
        RESUME into that one."""
        if resume.thrown:  # it came back out of the interrupted program: nothing caught it
            raise KrlRuntimeError("RESUME found no routine to return to (please report this)")
        declaring = resume.frame
        while declaring not in self.threads[-1].frames:
            thread = self.threads.pop()
            self.current = thread
            thread.gen.close()
        holder = self.threads[-1]
        resume.thrown = True
        holder.pending_throw = resume
        holder.wait = None
        self.current = holder

    # ------------------------------------------------------------------ system routines

    def system_routine(self, name: str):
        key = name.upper()
        if key == "BAS":
            return self._bas
        if key == "IR_STOPM":
            return lambda interp, call, frame: None
        return None

    def _bas(self, interp: Interpreter, call: ast.Call, frame: Frame):
        command = (
            interp.eval(call.args[0], frame) if call.args and call.args[0] is not None else None
        )
        value = (
            interp.eval(call.args[1], frame)
            if len(call.args) > 1 and call.args[1] is not None
            else 0
        )
        name = command.name if isinstance(command, EnumValue) else str(command)
        if name == "INITMOV":
            fresh, _ = self.system.initial_variables()
            variables = self.system.variables
            for key in ("$VEL", "$ACC", "$APO", "$VEL_AXIS", "$ACC_AXIS", "$ADVANCE", "$ORI_TYPE"):
                variables[key].value = fresh[key].value
        elif name == "PTP_PARAMS":
            self.system.variables["$VEL_AXIS"].value = [float(value)] * 6
        elif name == "CP_PARAMS":
            self.system.variables["$VEL"].value["CP"] = 2.0 * float(value) / 100.0
        else:
            raise KrlRuntimeError(f"BAS(#{name}) is not modelled by krlgen's controller")

    # ------------------------------------------------------------------ running

    def trace(self, frame: Frame, stmt: ast.Statement) -> None:
        self.last_statement = (frame.module.file, stmt.line, stmt.column)
        if self.lines_run is not None:
            where = (frame.module.file, stmt.line)
            self.lines_run[where] = self.lines_run.get(where, 0) + 1
        if self.trace_lines is not None:
            self.trace_lines.append(
                {"t": round(self.time_s, 6), "file": frame.module.file, "line": stmt.line}
            )

    def _step(self) -> bool:
        """Run the interpreter until it waits; False when the program has ended."""
        self.interp.work = 0
        while self.threads:
            firing = self.interrupts.next_firing(self.threads[-1].priority)
            if firing is not None:
                self._start_handler(firing)
                continue
            thread = self.threads[-1]
            self.current = thread
            if thread.pending_throw is None and thread.wait is not None and not thread.wait.ready():
                return True
            try:
                if thread.pending_throw is not None:
                    exc, thread.pending_throw = thread.pending_throw, None
                    thread.wait = thread.gen.throw(exc)
                else:
                    thread.wait = thread.gen.send(None)
            except StopIteration:
                self.threads.pop()
                # The last handler ended without RESUME: a braked robot goes on along its path.
                last_handler = thread.firing is not None and not any(t.firing for t in self.threads)
                if last_handler and self.main_run.stopped_on_path:
                    self.main_run.continue_path()
                continue
            except Resume as resume:
                self._handle_resume(resume)
        return False

    def _note_computing(self) -> None:
        top = self.threads[-1] if self.threads else None
        computing = top is not None and top.wait is not None and top.wait.reason == TIME_SLICE
        if not computing:
            self.computing_since = None
        elif self.computing_since is None:
            self.computing_since = self.time_s

    def _time_limit_message(self, until_s: float) -> str:
        message = f"still running after {until_s:g} s of simulated time, the time limit"
        if self.computing_since is not None:
            spent = self.time_s - self.computing_since
            message += (
                f"; for the last {spent:.2f} s it ran statements with no WAIT and no motion "
                "between them: an endless loop?"
            )
        return message

    def _main(self, target, args: tuple):
        root = Frame(target[0], target[1], depth=0)
        self.current.frames.append(root)
        yield from self.interp.call_with_values(target, args, root)
        yield Wait("END: the last motion", lambda: self.main_run.at_rest)

    def run(self, module: str, args: tuple = (), until_s: float = 60.0) -> RunResult:
        """Run the main routine of `module` with the Python values `args` (bool, int, float) as
        its arguments, until its END, an error, or `until_s` of simulated time."""
        entry = self.program.modules.get(module.upper())
        if entry is None or module.upper() not in entry.routines:
            raise KrlRuntimeError(f"no module {module} in the loaded tree")
        target = (entry.routines[module.upper()], entry)
        main = Thread(gen=None)
        self.threads = [main]
        self.current = main
        main.gen = self._main(target, args)
        error = None
        try:
            while True:
                # The cell catches up with this tick first (its barriers switch at times within
                # the last cycle), then the controller samples what it sees now.
                for hook in self.tick_hooks:
                    hook(self)
                self.system.sample_inputs()
                self.system.update_cycflags()
                self.motions.run_due_actions()
                self.interrupts.detect()
                self._operator(self.time_s)
                # Held by the operator the program does not go on; the edges its interrupts
                # detect meanwhile stay pending and run when it starts again.
                if not self.operator_stopped and not self._step():
                    break
                self._note_computing()
                self.main_run.rate_goal = 0.0 if self.operator_stopped else self.system.override
                try:
                    self.main_run.tick()
                except KinematicsError as exc:
                    raise KrlRuntimeError(exc.message) from None
                self._collect_motion_events()
                self._take_message()
                self.time_s += self.tick_s
                self.system.advance(round(self.tick_s * 1000))
                if self.time_s > until_s + 1e-9:
                    raise KrlRuntimeError(self._time_limit_message(until_s))
        except KrlRuntimeError as exc:
            error = exc
            if not exc.file and self.last_statement:
                exc.at(*self.last_statement)
        except RecursionError:
            # Blocks within the parser's limits, but in routines called inside each other
            # deeper than Python's stack follows: the program's nesting, said at its line.
            error = KrlRuntimeError(
                "calls and blocks nested deeper than krlgen's interpreter follows (blocks "
                "within blocks within called routines): flatten the program here"
            )
            if self.last_statement:
                error.at(*self.last_statement)
        except (
            ArithmeticError,
            TypeError,
            ValueError,
            KeyError,
            IndexError,
            AttributeError,
        ) as exc:
            # A program the model cannot handle must still end with a message, not a traceback.
            error = KrlRuntimeError(
                f"krlgen's controller model failed here ({type(exc).__name__}: "
                f"{exc}); please report this program"
            )
            if self.last_statement:
                error.at(*self.last_statement)
        self._collect_motion_events()
        self._take_message()
        return RunResult(
            "error" if error else "ok",
            error,
            round(self.time_s, 6),
            self.events,
            self.trace_lines or [],
        )

    def _take_message(self) -> None:
        """A message the program sent through $MSG_T, logged as an event."""
        message = self.system.take_message()
        if message is not None:
            self.events.append({"t": round(self.time_s, 6), "kind": "message", **message})

    def system_function(self, name: str) -> Callable | None:
        """A system function that needs the controller (KSS 8's SET_KRLMSG), or None."""
        if name == "SET_KRLMSG" and self.facts.has_system_routine("SET_KRLMSG"):
            return self._set_krlmsg
        return None

    def _set_krlmsg(self, kind, message, parameters=None, options=None) -> int:
        """SET_KRLMSG(type, message, parameters[], options): the message goes to the message
        window (an event) and its handle comes back, > 0 [S3]."""
        if not isinstance(kind, EnumValue) or not isinstance(message, dict):
            raise KrlRuntimeError("SET_KRLMSG needs a message type (#NOTIFY ...) and a KRLMSG_T")
        self.messages_sent += 1
        self.events.append(
            {
                "t": round(self.time_s, 6),
                "kind": "message",
                "type": kind.name,
                "module": string_of(message.get("MODUL") or []),
                "text": string_of(message.get("MSG_TXT") or []),
                "number": message.get("NR") if isinstance(message.get("NR"), int) else None,
            }
        )
        return self.messages_sent

    def _operator(self, now: float) -> None:
        """The operator's stop or start and override changes due at `now`, logged as events."""
        stopped = any(at <= now + 1e-9 < until for at, until in self.operator_stops)
        if stopped != self.operator_stopped:
            self.operator_stopped = stopped
            kind = "operator_stop" if stopped else "operator_start"
            self.events.append({"t": round(now, 6), "kind": kind})
        while self.override_changes and self.override_changes[0][0] <= now + 1e-9:
            (_, percent), self.override_changes = (
                self.override_changes[0],
                self.override_changes[1:],
            )
            self.system.variables["$OV_PRO"].value = int(percent)
            self.events.append({"t": round(now, 6), "kind": "override", "percent": int(percent)})

    def _collect_motion_events(self) -> None:
        for time_s, kind, block in self.main_run.events:
            self.motions.schedule_triggers(time_s, kind, block)
            tag = block.tag or (None, 0, "")
            self.events.append(
                {"t": round(time_s, 6), "kind": kind, "file": tag[2], "line": tag[1]}
            )

    def data_lists(self) -> dict:
        """The data-list variables whose name only one module of the tree declares: {NAME:
        value} (upper case), JSON-ready. A name two modules declare is in data_by_module only:
        either value alone would be the wrong one for the other module."""
        seen: dict[str, int] = {}
        for module in self.program.modules.values():
            for name in module.cells:
                seen[name] = seen.get(name, 0) + 1
        return {
            name: value
            for values in self.data_by_module().values()
            for name, value in values.items()
            if seen[name] == 1
        }

    def data_by_module(self) -> dict:
        """Every data-list variable of the tree under its module: {MODULE: {NAME: value}}."""
        return {
            module.name: {
                name: _json(cell.value, cell.type, self.program.types)
                for name, cell in module.cells.items()
            }
            for module in self.program.modules.values()
        }

    def changed_data(self) -> list[str]:
        """Data-list variables whose value the run changed (not written back to any file)."""
        changed = []
        for module in self.program.modules.values():
            for name, cell in module.cells.items():
                if cell.value != module.initial.get(name):
                    changed.append(f"{module.name}.{name}")
        return changed


def _json(value, t: KrlType, types):
    from verifier.controller.values import string_of

    if value is UNSET:
        return None
    if t.dims:
        if t.name == "CHAR" and len(t.dims) == 1:
            return string_of(value)
        return [_json(v, KrlType(t.name, t.dims[1:]), types) for v in value]
    if isinstance(value, EnumValue):
        return f"#{value.name}"
    if isinstance(value, dict):
        return {
            k: _json(v, types.member_type(t.name, k) or KrlType("?"), types)
            for k, v in value.items()
        }
    return value
