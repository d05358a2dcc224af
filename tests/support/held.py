"""`krlgen ARGS...` in this process, held at a chosen moment of its work until a signal ends it.

A test that interrupts a command must not race it: waiting for some CPU time or a sleep, then
signalling, fails as soon as the machine or the code is faster than the test assumed. This runs
the real command line (its real trials, its real signal handling) and, when its work reaches the
moment named, writes one line to the file descriptor it was given and waits for a signal. The
test reads that line and signals: the command is in the middle of its work by construction.

    python held.py FD MOMENT ARGS...

MOMENT is one of
  sim:S          a trial's simulated time reaches S seconds (the controller and the physics under
                 way); in a sweep's worker processes too, each writing its own line
  journaled:N    the study's journal (--report DIR) holds N trials, its line and count written
  falsified:N    a search's journal (krlgen falsify --report DIR) holds N trials

Ctrl-C reaches the command as in a terminal: SIGINT raises KeyboardInterrupt even where the tests
run with SIGINT ignored (a CI job started in the background inherits SIG_IGN).
"""

from __future__ import annotations

import os
import signal
import sys
from contextlib import contextmanager


def hold(fd: int) -> None:
    """Say so on `fd`, then wait until a signal's handler raises (or the signal kills)."""
    os.write(fd, f"held {os.getpid()}\n".encode())
    while True:
        signal.pause()


def hold_in_trials(fd: int, at_s: float) -> None:
    from verifier.controller.krc import Controller

    run = Controller.run

    def held_run(self, *args, **kwargs):
        def at_time(controller) -> None:
            if controller.time_s >= at_s:
                hold(fd)

        self.tick_hooks.insert(0, at_time)
        return run(self, *args, **kwargs)

    Controller.run = held_run


def hold_once_journaled(fd: int, trials: int) -> None:
    # The journal's line and the interrupt message's count are written with the signals held
    # (krlgen.cli.sweeps._interrupts_held): the hold comes after that block, as a Ctrl-C does.
    from krlgen.cli import sweeps
    from verifier.experiments import journal

    appended = [0]
    append = journal.Journal.append

    def counted_append(self, result) -> None:
        append(self, result)
        appended[0] += 1

    held_block = sweeps._interrupts_held

    @contextmanager
    def then_held():
        with held_block():
            yield
        if appended[0] >= trials:
            hold(fd)

    journal.Journal.append = counted_append
    sweeps._interrupts_held = then_held


def hold_once_searched(fd: int, trials: int) -> None:
    from verifier.experiments.falsify_trials import FalsifyJournal

    write = FalsifyJournal.trial

    def then_held(self, tried, result) -> None:
        write(self, tried, result)
        if self.held >= trials:
            hold(fd)

    FalsifyJournal.trial = then_held


def main() -> None:
    fd, moment, *args = sys.argv[1:]
    kind, _, value = moment.partition(":")
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if kind == "sim":
        hold_in_trials(int(fd), float(value))
    elif kind == "journaled":
        hold_once_journaled(int(fd), int(value))
    elif kind == "falsified":
        hold_once_searched(int(fd), int(value))
    else:
        raise SystemExit(f"held.py: unknown moment {moment!r}")
    from krlgen.cli import main as krlgen

    krlgen(args, prog_name="krlgen")


if __name__ == "__main__":
    main()
