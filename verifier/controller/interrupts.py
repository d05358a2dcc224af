"""Interrupts: declarations with their scope, ON/OFF/ENABLE/DISABLE, edge detection, the queue.

Model (docs/sources.md has the sources, docs/model-assumptions.md the choices):
- `INTERRUPT DECL` is a statement; it belongs to the frame that ran it and disappears when that
  frame returns (or RESUME unwinds it), unless it is GLOBAL. Declaring a number again replaces it.
- How many may be declared and switched on, and which numbers are the system's, are the
  controller's facts (krlgen.model.controllers).
- The condition is evaluated once per IPO tick; a FALSE -> TRUE edge fires. `INTERRUPT ON` takes
  the condition's value at that moment as the last one, so a condition already TRUE does not fire.
- A firing latches $POS_INT/$AXIS_INT at the detecting tick. While DISABLEd one edge is stored
  and handled at ENABLE. INTERRUPT OFF drops the interrupt's stored and pending firings.
- Pending firings run highest priority (smallest number) first; a firing interrupts a running
  handler only if its priority is higher.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from krlgen.model.controllers import ControllerProfile
from verifier.controller.values import KrlRuntimeError
from verifier.krl import ast


@dataclass(eq=False)
class Declared:
    number: int
    condition: ast.Expr | None  # None: a TRIGGER's subprogram call, fired once without one
    handler: ast.Call
    frame: object  # the declaring interpreter Frame
    is_global: bool
    on: bool = False
    enabled: bool = True
    last: bool = False
    stored: object | None = None  # a firing kept while disabled


@dataclass
class Firing:
    """One detected edge: the interrupt, when, and where the robot was ($POS_INT/$AXIS_INT)."""

    declared: Declared
    time_s: float
    axes: tuple[float, ...]
    pose: dict = field(default_factory=dict)


class Interrupts:
    """The interrupt table of the robot interpreter."""

    def __init__(self, evaluate, latch, facts: ControllerProfile):
        self.facts = facts
        self.table: dict[int, Declared] = {}
        self.pending: list[Firing] = []
        self._evaluate = evaluate  # (expr, frame) -> bool
        self._latch = latch  # (declared) -> Firing at this tick

    def declare(self, stmt: ast.InterruptDecl, frame, number: int) -> None:
        if self.facts.interrupt_problem(number, stmt.handler.name) is not None:
            raise KrlRuntimeError(
                f"interrupt {number}: not a user interrupt ({self.facts.user_interrupts})"
            )
        most = self.facts.declared_interrupts_max
        if number not in self.table and len(self.table) >= most:
            raise KrlRuntimeError(f"more than {most} interrupts declared")
        self.table[number] = Declared(number, stmt.condition, stmt.handler, frame, stmt.is_global)

    def _targets(self, number: int | None, action: str) -> list[Declared]:
        if number is None:
            return list(self.table.values())
        declared = self.table.get(number)
        if declared is None:
            raise KrlRuntimeError(
                f"INTERRUPT {action} {number}: interrupt {number} is not declared"
            )
        return [declared]

    def switch(self, action: str, number: int | None, frame) -> None:
        for declared in self._targets(number, action):
            if action == "ON":
                if not declared.on:
                    most = self.facts.active_interrupts_max
                    if sum(d.on for d in self.table.values()) >= most:
                        raise KrlRuntimeError(f"more than {most} interrupts on at once")
                    declared.on = True
                    declared.enabled = True
                    declared.last = self._value(declared)
            elif action == "OFF":
                # Off, an interrupt runs no handler any more: not for an edge it stored while
                # disabled, nor for one detected but still waiting for its turn (a handler of
                # higher priority running, the program held by the operator).
                declared.on = False
                declared.stored = None
                self.pending = [f for f in self.pending if f.declared is not declared]
            elif action == "ENABLE":
                declared.enabled = True
                if declared.stored is not None:
                    self.pending.append(declared.stored)
                    declared.stored = None
            elif action == "DISABLE":
                declared.enabled = False

    def _value(self, declared: Declared) -> bool:
        value = self._evaluate(declared.condition, declared.frame)
        if not isinstance(value, bool):
            raise KrlRuntimeError(f"the condition of interrupt {declared.number} is not BOOL")
        return value

    def detect(self) -> None:
        """Once per tick: evaluate every active condition and queue the rising edges."""
        for declared in list(self.table.values()):
            if not declared.on:
                continue
            now = self._value(declared)
            if now and not declared.last:
                firing = self._latch(declared)
                if declared.enabled:
                    self.pending.append(firing)
                else:
                    declared.stored = firing
            declared.last = now

    def next_firing(self, running_priority: int | None) -> Firing | None:
        """The pending firing to run now: the highest priority, if it outranks the running one."""
        if not self.pending:
            return None
        best = min(self.pending, key=lambda f: f.declared.number)
        if running_priority is not None and best.declared.number >= running_priority:
            return None
        self.pending.remove(best)
        return best

    def frame_left(self, frame) -> None:
        """A frame returned: its non-GLOBAL declarations are gone (and their pending firings)."""
        gone = [n for n, d in self.table.items() if d.frame is frame and not d.is_global]
        for n in gone:
            del self.table[n]
        self.pending = [
            f
            for f in self.pending
            if f.declared.number not in gone or self.table.get(f.declared.number) is f.declared
        ]
