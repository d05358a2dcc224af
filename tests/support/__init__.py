"""What the tests share besides fixtures: where the sample cells are, and how to edit their text.

tests/ is on sys.path (pytest's rootdir and prepend import mode), so every test, in tests/ or in
tests/verifier/, imports this as `support`. The helpers for KRL given as text and for the command
line live in the modules beside this one.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
SAMPLES = ROOT / "samples"
SAMPLE_CELLS = sorted(SAMPLES.glob("*.yaml"))


def mutate(text: str, old: str, new: str) -> str:
    """`text` with `old` replaced by `new`; `old` must be in it, so a test cannot go stale."""
    assert old in text, f"the sample no longer contains {old!r}"
    return text.replace(old, new, 1)


def line_of(text: str, fragment: str) -> int:
    """The 1-based line on which `fragment` first stands in `text`."""
    assert fragment in text, fragment
    return text[: text.index(fragment)].count("\n") + 1
