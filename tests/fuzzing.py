"""How many examples a property test draws, and whether they are the same on every run.

`make test` runs the property tests derandomised: Hypothesis seeds itself from each test's name,
so every run, on every machine, draws the same examples and gives the same result. Examples that
once found a defect are kept as `@example(...)` beside their test, so they run every time.
`make fuzz` sets KRLGEN_FUZZ to a factor: new random examples on every run, that many times as
many, and the ones that fail kept in `.hypothesis/` for the next fuzz run.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

FUZZ_FACTOR = int(os.environ.get("KRLGEN_FUZZ", "0") or 0)

COMMON = {"deadline": None, "print_blob": True, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("repeatable", derandomize=True, **COMMON)
settings.register_profile("fuzz", derandomize=False, **COMMON)
settings.load_profile("fuzz" if FUZZ_FACTOR else "repeatable")


def examples(n: int) -> int:
    """`n` examples under `make test`; KRLGEN_FUZZ times as many under `make fuzz`."""
    return n * FUZZ_FACTOR if FUZZ_FACTOR else n
