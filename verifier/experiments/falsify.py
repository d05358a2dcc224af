"""`krlgen falsify`: a search over the cell's envelope and the operator's actions for the trial
that breaks a safety property (verifier.trial.properties), in the manner of the falsification
tools for cyber-physical systems (S-TaLiRo, Breach): the properties' margins guide the search,
which drives each towards 0; a trial that breaks one is shrunk towards the nominal cell and
handed back as a scenario a person can replay (verifier.trial.scenario).

The search (`Falsifier.steps`, a generator of batches of trials: the caller runs each batch
where it likes and sends the results back):

1. the nominal cell;
2. the envelope's edges, one coordinate at a time (each at its low and its high end, the rest
   nominal), and a few uniform draws: where each property's margin is smallest is where its
   search starts;
3. per property, CMA-ES (the `cma` package) from that point, one generation per batch for each
   property not yet broken, with restarts from a uniform draw and a doubled population when it
   stalls (IPOP), and a share of uniform draws in every batch;
4. a property's search goes on for `deepen` generations after it first broke, driving its
   margin lower;
5. each property broken is shrunk: its inputs moved back towards the nominal cell one at a time
   while it still breaks clearly (as Hypothesis shrinks), the operator's actions left out where
   they are not needed; shrinking moves in the cube, so it stays inside the envelope.

`strategy="uniform"` draws every trial uniformly from the envelope: the baseline a search must
beat (bench/falsify.py). No counterexample is no proof: "none found in N trials".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass, field

import numpy as np

from krlgen.model.cell import Cell
from verifier.experiments.envelope import Space
from verifier.experiments.sweep import trial_seed
from verifier.trial.properties import PROPERTIES
from verifier.trial.scenario import Scenario

# The properties a search drives: each has a margin that varies with the trial's inputs.
# result_agrees is a yes or no; every trial checks it.
SEARCHED = tuple(name for name in PROPERTIES if name != "result_agrees")
# What a crashed trial counts as for a search's objective: far from breaking anything.
CRASH_MARGIN = 1e3
UNIFORM_SHARE = 0.15  # of every batch of the guided search
INITIAL_UNIFORM = 0.04  # of the budget, drawn with the edges
SIGMA0 = 0.2  # CMA-ES's first step, in the cube's units
RESTART_SIGMA = 0.3
STALL_GENERATIONS = 6  # without a better margin: restart
POPSIZE_MAX = 32
SHRINK_STEPS = (1.0, 0.75, 0.5, 0.25)
SHRINK_CLEAR = 0.1  # how far below 0 a shrunk trial's margin must stay (mm or N) ...
SHRINK_KEEP = 0.5  # ... or this share of the worst trial's margin, where that is less  # how far back towards the nominal each try goes
UNIFORM_BATCH = 16  # trials per batch of the uniform strategy


@dataclass
class Tried:
    """One trial of the search: its number, why it was run, its point of the cube (None for a
    shrinking try) and scenario, and its result (verifier.experiments.falsify_trials.Margins)."""

    index: int
    kind: str  # "nominal", "edge", "uniform", "cma:<property>", "shrink:<property>"
    u: list[float] | None
    scenario: Scenario
    result: object = None
    left_out: list[str] = field(default_factory=list)  # the operator's actions a shrink left out


@dataclass
class Finding:
    """What the search found of one property."""

    name: str
    searched: bool
    smallest: float | None = None  # the smallest margin of any trial
    smallest_at: int | None = None  # its trial
    first_broken: int | None = None  # the first trial that broke it
    counterexample: Tried | None = None  # shrunk
    shrink_trials: int = 0

    @property
    def broken(self) -> bool:
        return self.first_broken is not None


@dataclass
class Report:
    findings: dict[str, Finding]
    trials: int  # the search's, shrinking not counted
    shrink_trials: int
    crashed: list[Tried] = field(default_factory=list)
    budget: int = 0


class _Cma:
    """One property's CMA-ES, restarted when it stalls."""

    def __init__(self, n: int, x0: np.ndarray, seed: int, popsize: int, sigma: float):
        import cma

        self.seed, self.popsize = seed, popsize
        options = {
            "bounds": [0.0, 1.0],
            "seed": seed,
            "popsize": popsize,
            "verbose": -9,
            "CMA_stds": None,
        }
        self.es = cma.CMAEvolutionStrategy(np.clip(x0, 0.0, 1.0), sigma, options)
        self.best = math.inf
        self.stalled = 0
        self.asked: list[np.ndarray] = []

    def ask(self) -> list[np.ndarray]:
        self.asked = [np.clip(x, 0.0, 1.0) for x in self.es.ask()]
        return self.asked

    def tell(self, margins: list[float]) -> None:
        self.es.tell(self.asked, margins)
        best = min(margins)
        if best < self.best - 1e-3:
            self.best, self.stalled = best, 0
        else:
            self.stalled += 1
        # Every trial of the generation had the same margin (a wide object the size check
        # refused: the jaws never came near it, whatever the rest): no direction to follow.
        self.flat = max(margins) - min(margins) < 1e-9

    flat = False

    @property
    def spent(self) -> bool:
        return bool(self.es.stop()) or self.stalled >= STALL_GENERATIONS or self.flat


class Falsifier:
    """The search of `cell`'s envelope for `budget` trials; `properties` the ones searched for
    (all but result_agrees by default; every trial judges all)."""

    def __init__(
        self,
        cell: Cell,
        seed: int,
        budget: int,
        properties: tuple[str, ...] = SEARCHED,
        strategy: str = "guided",
        nominal_s: float | None = None,
        shrink: bool = True,
        deepen: int = 2,
    ):
        if strategy not in ("guided", "uniform"):
            raise ValueError(f"strategy {strategy!r}: guided or uniform")
        self.cell = cell
        self.seed = seed
        self.budget = budget
        self.properties = tuple(properties)
        self.strategy = strategy
        self.shrink = shrink  # False: a counterexample is the first trial that broke it
        # CMA-ES generations a property's search goes on after it first broke, driving the
        # margin lower before shrinking (0: stop at the first break, as the bench does)
        self.deepen = deepen
        self._deepened: dict[str, int] = {}
        self.space = Space(cell, nominal_s or 10.0)
        self._measured = nominal_s is not None
        self.tried: list[Tried] = []
        self.findings = {name: Finding(name, name in self.properties) for name in PROPERTIES}
        self._rng = np.random.default_rng([seed, 1])
        self._cma: dict[str, _Cma] = {}
        self._restarts: dict[str, int] = {}

    # --- the search ------------------------------------------------------------------------

    def steps(self) -> Generator[list[Tried], list, Report]:
        """Batches of trials to run; send each batch's results (in its order) back. Returns
        the report once the budget is spent or every property searched for is broken."""
        # Both strategies start with the nominal cell: its length sets the operator's horizon
        # (envelope.Space.horizon_s), so that the two search the same envelope.
        yield from self._run(self._batch([("nominal", self.space.nominal())]))
        if self.strategy == "uniform":
            while self._left() and not self._all_broken():
                size = min(self._left(), UNIFORM_BATCH)
                yield from self._run(self._batch([self._uniform() for _ in range(size)]))
        else:
            first = [("edge", u) for u in self._edges()]
            first += [self._uniform() for _ in range(self._initial_uniform())]
            yield from self._run(self._batch(first[: self._left()]))
            while self._left() and not self._all_broken():
                batch = self._generation()
                if not batch:
                    break
                results = yield from self._run(batch)
                self._tell(batch, results)
        searched = len(self.tried)
        shrunk = 0
        # Every property broken is shrunk, those searched for and the silent failure (judged on
        # every trial); one broken by chance on the way to another is reported as found.
        for name, finding in self.findings.items():
            if not finding.broken or not (name in self.properties or name == "result_agrees"):
                continue
            if not self.shrink:
                finding.counterexample = self.tried[finding.first_broken]
            else:
                before = len(self.tried)
                yield from self._shrink(finding)
                finding.shrink_trials = len(self.tried) - before
                shrunk += finding.shrink_trials
        crashed = [t for t in self.tried if getattr(t.result, "crash", None)]
        return Report(self.findings, searched, shrunk, crashed, self.budget)

    def _run(self, batch: list[Tried]) -> Generator[list[Tried], list, list]:
        """Hand `batch` out, take its results, note what they say of every property."""
        if not batch:
            return []
        results = yield batch
        for tried, result in zip(batch, results, strict=True):
            tried.result = result
            self.tried.append(tried)
            if not tried.kind.startswith("shrink:"):
                self._note(tried)
        if not self._measured and batch[0].kind == "nominal":
            cycle = getattr(results[0], "cycle_time_s", None)
            if cycle:  # the operator's horizon: the nominal trial's length
                self.space.measured(float(cycle), batch[0].scenario.override)
            self._measured = True
        return results

    def _note(self, tried: Tried) -> None:
        margins = tried.result.margins or {}
        for name, finding in self.findings.items():
            margin = margins.get(name)
            if margin is None:
                continue
            if finding.smallest is None or margin < finding.smallest:
                finding.smallest, finding.smallest_at = margin, tried.index
            if margin <= 0 and finding.first_broken is None:
                finding.first_broken = tried.index

    def _left(self) -> int:
        return self.budget - len(self.tried)

    def _all_broken(self) -> bool:
        """Every property searched for is broken, and its search has driven it lower for
        `deepen` generations since (a counterexample that breaks it clearly, not just)."""
        return all(self._done(name) for name in self.properties)

    def _done(self, name: str) -> bool:
        if not self.findings[name].broken:
            return False
        # a property a uniform or edge trial broke before its CMA-ES ran needs no deepening:
        # its worst trial is the one to shrink
        return name not in self._cma or self._deepened.get(name, 0) >= self.deepen

    def _batch(self, points: list[tuple[str, np.ndarray]]) -> list[Tried]:
        """The trials of the next batch, (kind, point of the cube) each: numbered on from the
        trials run, each with its number's seed."""
        batch = []
        for k, (kind, u) in enumerate(points):
            index = len(self.tried) + k
            u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
            scenario = self.space.scenario(u, trial_seed(self.seed, 0, index))
            batch.append(Tried(index, kind, [round(float(x), 6) for x in u], scenario))
        return batch

    def _uniform(self) -> tuple[str, np.ndarray]:
        return "uniform", self._rng.uniform(0.0, 1.0, self.space.n)

    def _initial_uniform(self) -> int:
        return max(4, round(INITIAL_UNIFORM * self.budget))

    def _edges(self) -> list[np.ndarray]:
        """Each coordinate with a nominal value at its low and its high end, the rest nominal."""
        nominal = self.space.nominal()
        points = []
        for n, d in enumerate(self.space.dims):
            if d.nominal is None:
                continue
            for end in (0.0, 1.0):
                if abs(nominal[n] - end) > 1e-9:
                    u = nominal.copy()
                    u[n] = end
                    points.append(u)
        return points

    def _best_point(self, name: str) -> np.ndarray:
        """The point of the trial with `name`'s smallest margin (the nominal's before any)."""
        best = None
        for tried in self.tried:
            if tried.u is None or tried.result is None or not tried.result.margins:
                continue
            margin = tried.result.margins.get(name)
            if margin is not None and (best is None or margin < best[0]):
                best = (margin, tried.u)
        return np.array(best[1]) if best else self.space.nominal()

    def _generation(self) -> list[Tried]:
        """One generation of each unbroken property's CMA-ES, and the uniform share."""
        points: list[tuple[str, np.ndarray]] = []
        for k, name in enumerate(self.properties):
            if self._done(name):
                continue
            search = self._cma.get(name)
            if self.findings[name].broken:
                self._deepened[name] = self._deepened.get(name, 0) + 1
            elif search is None or search.spent:
                search = self._restart(name, k, search)
            points += [(f"cma:{name}", x) for x in search.ask()]
        uniform = math.ceil(len(points) * UNIFORM_SHARE / (1 - UNIFORM_SHARE))
        points += [self._uniform() for _ in range(uniform)]
        left = self._left()
        if len(points) > left:  # the last batch: what the budget allows, uniform draws only
            points = [self._uniform() for _ in range(left)]
        return self._batch(points)

    def _restart(self, name: str, k: int, previous: _Cma | None) -> _Cma:
        n = self.space.n
        restarts = self._restarts.get(name, 0)
        self._restarts[name] = restarts + 1
        seed = int(np.random.SeedSequence([self.seed, 2, k, restarts]).generate_state(1)[0]) + 1
        default = 4 + int(3 * math.log(max(n, 2)))
        if previous is None:
            search = _Cma(n, self._best_point(name), seed, default, SIGMA0)
        else:
            # IPOP: a search that stalled starts again elsewhere with twice the population; one
            # on a plateau (flat) starts again elsewhere as it was, a wide look around a new point
            popsize = previous.popsize if previous.flat else min(POPSIZE_MAX, previous.popsize * 2)
            x0 = self._rng.uniform(0.0, 1.0, n)
            search = _Cma(n, x0, seed, popsize, RESTART_SIGMA)
        self._cma[name] = search
        return search

    def _tell(self, batch: list[Tried], results: list) -> None:
        """Each search's margins of its generation (a last batch of uniform draws has none)."""
        for name, search in self._cma.items():
            mine = [t for t in batch if t.kind == f"cma:{name}"]
            if not mine:
                continue
            margins = []
            for tried in mine:
                m = (tried.result.margins or {}).get(name)
                margins.append(CRASH_MARGIN if m is None else float(m))
            search.tell(margins)

    # --- shrinking ---------------------------------------------------------------------------

    def _shrink(self, finding: Finding) -> Generator[list[Tried], list, None]:
        """Move the inputs of `finding`'s worst trial back towards the nominal cell, one at a
        time, as far as it still breaks: the counterexample. Shrinking moves in the cube, so a
        shrunk counterexample stays inside the envelope (a bundle thicker than the aperture
        shrinks to the thinnest bundle the envelope has, not to the cable form's diameter)."""
        name = finding.name
        worst = min(
            (t for t in self.tried if (t.result.margins or {}).get(name) is not None),
            key=lambda t: t.result.margins[name],
        )
        if worst.u is None:  # a trial of an earlier shrinking: it is its own counterexample
            finding.counterexample = worst
            return
        seed = worst.scenario.seed
        # A shrunk trial must still break it clearly: by SHRINK_CLEAR (0.1 mm, 0.1 N), or by
        # half the worst trial's margin where that is less. A counterexample on the edge of
        # breaking (a 0.01 N touch) says little, and another machine's floating point might
        # not break it.
        keep = max(SHRINK_KEEP * worst.result.margins[name], -SHRINK_CLEAR)
        current, u, left_out = worst, np.array(worst.u), frozenset()
        nominal = self.space.nominal()
        for what in self.space.shrinkable(left_out):
            if isinstance(what, str):  # an operator's action: left out altogether
                tries = [(u, left_out | {what})]
            else:
                tries = []
                for step in SHRINK_STEPS:
                    moved = u.copy()
                    moved[what] = u[what] + step * (nominal[what] - u[what])
                    if self.space.dims[what].whole and step != 1.0:
                        continue  # a mode, what hangs there: all the way back or not at all
                    if abs(moved[what] - u[what]) > 1e-9:
                        tries.append((moved, left_out))
            batch = []
            for k, (point, out) in enumerate(tries):
                scenario = self.space.scenario(point, seed, without=out)
                if scenario == current.scenario:
                    continue
                rounded = [round(float(x), 6) for x in point]
                batch.append(Tried(len(self.tried) + k, f"shrink:{name}", rounded, scenario))
                batch[-1].left_out = sorted(out)
            if not batch:
                continue
            results = yield from self._run(batch)
            for tried, result in zip(batch, results, strict=True):
                margin = (result.margins or {}).get(name)
                if margin is not None and margin <= keep:
                    current, u = tried, np.array(tried.u)
                    left_out = frozenset(tried.left_out)
                    break
        finding.counterexample = current


def search(falsifier: Falsifier, run: Callable[[list[Tried]], list]) -> Report:
    """Drive `falsifier`'s search to its end, each batch run by `run` (a Runner's, say)."""
    steps = falsifier.steps()
    try:
        batch = next(steps)
        while True:
            batch = steps.send(run(batch))
    except StopIteration as stop:
        return stop.value
