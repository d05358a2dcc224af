"""A sweep's trials on a dask.distributed cluster (`--scheduler tcp://host:8786`) instead of local
processes, with the same results trial by trial.

A worker may stand on another machine: it cannot read the program folder of this one. So each
trial is sent as data, the condition's cell and the program's KRL files as bytes, and a worker
writes each program it is sent once into a temporary folder of its own. A trial is a pure
function of what it is sent (the seed is in it), so a trial whose worker died is simply run again
on another. `distributed` is imported only here, and only when a sweep runs on a cluster.
"""

from __future__ import annotations

import asyncio
import hashlib
import logging
import signal
import socket
import tempfile
import threading
import uuid
from collections.abc import Callable
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path

from krlgen.model.diagnostics import KrlgenError
from verifier.experiments.sweep import TrialResult, _terminated, run_trial

# How long the scheduler may take to answer before its address counts as unreachable.
CONNECT_TIMEOUT_S = 5.0
# Runs of a trial that raised on its worker (a full disk there); a worker that dies is not
# counted here: the scheduler runs its trials on another (distributed.scheduler.allowed-failures).
RETRIES = 2


class ClusterError(KrlgenError):
    """The cluster cannot run the sweep: its scheduler cannot be reached or was lost, or it
    cannot run the trials; `str()` is one line for the command's message."""


@dataclass(frozen=True)
class ProgramFiles:
    """A program folder's KRL files as data: (file name, bytes) pairs, and their digest."""

    files: tuple[tuple[str, bytes], ...]
    digest: str


def program_files(folder: Path) -> ProgramFiles | Path:
    """The KRL files of `folder` as they are read for a trial; the folder itself when it cannot
    be read (its trials then crash on the worker as they would here)."""
    from verifier.krl.program_tree import KRL_SUFFIXES

    try:
        paths = [
            p for p in sorted(folder.iterdir()) if p.is_file() and p.suffix.lower() in KRL_SUFFIXES
        ]
        files = tuple((p.name, p.read_bytes()) for p in paths)
    except OSError:
        return folder
    digest = hashlib.sha256()
    for name, data in files:
        digest.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return ProgramFiles(files, digest.hexdigest())


# On a worker: the folders of the programs it was sent, by digest, removed when it exits.
_FOLDERS: dict[str, tempfile.TemporaryDirectory] = {}
_FOLDERS_LOCK = threading.Lock()  # a worker may run trials in several threads


def program_folder(program: ProgramFiles) -> Path:
    """The folder on this machine holding `program`, written the first time it is asked for (the
    same folder every time after, so the parsed program is cached as in a local sweep)."""
    with _FOLDERS_LOCK:
        held = _FOLDERS.get(program.digest)
        if held is None:
            held = tempfile.TemporaryDirectory(prefix="krlgen-program-")
            for name, data in program.files:
                (Path(held.name) / name).write_bytes(data)
            _FOLDERS[program.digest] = held
        return Path(held.name)


def run_sent_trial(job: tuple) -> TrialResult:
    """On a worker: `run_trial` of a job whose program came as data."""
    cell, program, *rest = job
    folder = program_folder(program) if isinstance(program, ProgramFiles) else program
    return run_trial((cell, folder, *rest))


@contextmanager
def connected(address: str | None):
    """A distributed.Client of the scheduler at `address` for the `with` block, closed after it;
    None when `address` is None. ClusterError when it cannot be reached within
    CONNECT_TIMEOUT_S."""
    if not address:
        yield None
        return
    _reach(address)
    from distributed import Client

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - whatever stops the client is said in one line
        raise ClusterError(f"cannot reach {address}: {_reason(exc)}") from None
    # The command says in one line what went wrong; distributed's own log of it (a lost
    # scheduler's tracebacks) would bury that line.
    # (distributed sets some of its loggers' levels itself: each is quietened, not the parent).
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] == "distributed"]
    logs = {name: logging.getLogger(name) for name in ["distributed", *names]}
    levels = {name: log.level for name, log in logs.items()}
    for log in logs.values():
        log.setLevel(logging.CRITICAL)
    try:
        yield client
    finally:
        with suppress(Exception):  # a scheduler gone meanwhile: nothing left to close
            client.close(timeout=CONNECT_TIMEOUT_S)
        for name, log in logs.items():
            log.setLevel(levels[name])


def _reach(address: str) -> None:
    """Fail fast, with the network's own reason, where nothing listens at `address`, then check
    that a Dask scheduler answers there (a failed Client would hang on its way out)."""
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls"):
            host, port = parse_host_port(location)
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
    except (OSError, ValueError, TypeError) as exc:
        raise ClusterError(f"cannot reach {address}: {_reason(exc)}") from None

    async def handshake() -> None:
        comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
        await comm.close()

    try:
        asyncio.run(handshake())
    except Exception as exc:  # noqa: BLE001 - a service that is no scheduler fails in any way
        raise ClusterError(f"cannot reach {address}: {_reason(exc)}") from None


def _reason(exc: BaseException) -> str:
    """An exception of the network or of distributed as a short reason."""
    if isinstance(exc, socket.gaierror):
        return f"unknown host ({exc.strerror})"
    if isinstance(exc, TimeoutError):
        return f"no answer within {CONNECT_TIMEOUT_S:g} s"
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    if isinstance(exc, OSError) and exc.__cause__ is not None:
        return _reason(exc.__cause__)
    if isinstance(exc, (OSError, ValueError)):
        return str(exc).partition(">: ")[2] or str(exc)
    return f"no Dask scheduler answers there ({type(exc).__name__}: {str(exc)[:120]})"


def on_cluster(
    work: list[tuple], client, arrived: Callable[[TrialResult], None] | None = None
) -> list[TrialResult]:
    """The trials of `work` (sweep's jobs) on `client`'s cluster, in the order of `work`; each
    result is handed to `arrived`, here, as it comes back. Whatever ends the sweep early
    (Ctrl-C, SIGTERM, an error) cancels the trials still queued or running."""
    programs: dict[Path, ProgramFiles | Path] = {}
    sent = []
    for job in work:
        folder = job[1]
        if folder not in programs:
            programs[folder] = program_files(folder)
        sent.append((job[0], programs[folder], *job[2:]))

    def killed(n: int, exc: Exception) -> TrialResult:
        # The trial itself killed its workers, one after the other: a crashed trial.
        _, _, condition, k, seed, *_ = work[n]
        return TrialResult(condition, k, seed, None, crash=f"KilledWorker: {exc}")

    names = [f"{job[2]}-{job[3]}" for job in work]
    return _mapped(run_sent_trial, sent, names, client, killed, arrived)


def run_sent_fault(job: tuple):
    """On a worker: `fault_runs.fault_trial` of a job whose program came as data."""
    from verifier.experiments.fault_runs import fault_trial

    cell, program, seed, name, trial_options = job
    folder = program_folder(program) if isinstance(program, ProgramFiles) else program
    return fault_trial(cell, folder, seed, name, **trial_options)


def faults_on_cluster(cell, folder: Path, seed: int, names, client, **trial_options) -> list:
    """`--faults all` on `client`'s cluster: one FaultTrial per fault of `names`, in order."""
    from verifier.experiments.fault_runs import FaultTrial
    from verifier.trial.faults import faults_for

    program = program_files(folder)
    sent = [(cell, program, seed, name, trial_options) for name in names]

    def killed(n: int, exc: Exception) -> FaultTrial:
        expected = tuple(faults_for(cell, (names[n],))[0].expected)
        why = f"the trial crashed: KilledWorker: {exc}"
        return FaultTrial(names[n], None, expected, False, why)

    return _mapped(run_sent_fault, sent, list(names), client, killed)


def run_sent_scenario(numbered: tuple) -> tuple:
    """On a worker: a falsifier's trial (verifier.experiments.falsify_trials.run_scenario),
    with the number it was sent with."""
    from verifier.experiments.falsify_trials import run_scenario

    k, job = numbered
    return k, run_scenario(job)


def run_falsify_trials(jobs: list, indexes: list[int], client, arrived) -> None:
    """A falsifier's trials (ScenarioJob, their programs as data) on `client`'s cluster;
    `arrived(k, result)` with each job's place in `jobs` as it comes back."""
    from verifier.experiments.falsify_trials import Margins

    def killed(k: int, exc: Exception) -> tuple:
        return k, Margins(None, crash=f"KilledWorker: {exc}")

    names = [f"falsify-{index}" for index in indexes]
    _mapped(
        run_sent_scenario,
        list(enumerate(jobs)),
        names,
        client,
        killed,
        lambda numbered: arrived(*numbered),
    )


def _mapped(function, jobs: list[tuple], names: list[str], client, killed, arrived=None) -> list:
    """`function` of each job on the cluster, the results in the order of `jobs`; `killed(n,
    exc)` stands for the result of a job that killed its workers. Each result is handed to
    `arrived` as it comes back; whatever ends it early (Ctrl-C, SIGTERM, an error) cancels what
    is left."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    try:
        previous = signal.signal(signal.SIGTERM, _terminated)
    except ValueError:  # not the main thread: leave SIGTERM as it is
        previous = None
    run_id = uuid.uuid4().hex[:8]
    futures = []
    try:
        futures = client.map(
            function,
            jobs,
            key=[f"krlgen-trial-{run_id}-{name}" for name in names],
            retries=RETRIES,
            pure=False,
        )
        index = {future.key: n for n, future in enumerate(futures)}
        results: list = [None] * len(jobs)
        for future in as_completed(futures, loop=client.loop):
            n = index[future.key]
            try:
                results[n] = future.result()
            except KilledWorker as exc:
                results[n] = killed(n, exc)
            except Exception as exc:  # noqa: BLE001 - a cluster that cannot run trials at all
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                if "connection-lost" in first:  # distributed's FutureCancelledError
                    raise ClusterError(f"lost the scheduler during the sweep ({first})") from None
                raise ClusterError(
                    f"the cluster cannot run the trials: {type(exc).__name__}: {first} (is the "
                    "same krlgen installed beside the scheduler and every worker?)"
                ) from None
            if arrived is not None:
                arrived(results[n])
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return results
