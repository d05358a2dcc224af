"""Property tests: whatever the cell file or the KRL files hold, `krlgen verify` ends in a verdict
or a clear error that names the file (and the line), never in a traceback.

Each trial is cut to 0.5 s of simulated time, so a cell or a program that passes the input checks
costs a fraction of a second; that is enough to start the physical cell and the program.
"""

from __future__ import annotations

import itertools
import re
import shutil

import pytest
import yaml
from click.testing import Result
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from test_build_properties import mutated_cell
from test_parser_properties import DAT, SRC, mutated

import verifier.trial.verify
from fuzzing import examples
from support import SAMPLES
from support.cli import exit_code_of, invoke

SAMPLE_CELL = yaml.safe_load((SAMPLES / "cell.yaml").read_text(encoding="utf-8"))
TRIAL_S = 0.5
# The simulation section holds defaults the sample does not spell out; values there reach the
# physical cell's models, so they are worth mutating too.
SIMULATION = {
    "b1": {"spot_diameter_far": "12 mm", "gain_black_tape": 1.0, "noise": 0.05, "pulses": 3},
    "b2": {"beam_diameter": "1.6 mm", "rays": 5, "blocked_share_off": 0.3},
    "input_delay": "2 ms",
    "cable_links": 20,
}
FULL_CELL = {**SAMPLE_CELL, "simulation": SIMULATION}


def leaf_paths(value, path=()):
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in leaf_paths(v, (*path, k))]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in leaf_paths(v, (*path, i))]
    return [path]


LEAVES = leaf_paths(FULL_CELL)
SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-(10**12), 10**12)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from(["0", "-1 mm", "1e9 mm", "0 s", "30", "4", "1", "nan", "inf m/s", "25 kg"])
    | st.text(max_size=12)
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner),
    max_leaves=6,
)


EDGES = st.sampled_from([0, -1, 1e-9, 0.001, 0.05, 0.5, 1, 4, 25, 30, 180, 1000, 1e6])


@st.composite
def near_the_limits(draw, original):
    """A number at or past where the cell file's limits usually are, in the original's unit."""
    number = re.fullmatch(r"(-?[0-9.]+(?:e-?[0-9]+)?)\s*(.*)", str(original))
    if number is None or isinstance(original, bool):
        return draw(VALUES)
    value = draw(EDGES | st.sampled_from([float(number[1]) * 10, float(number[1]) / 10]))
    if isinstance(original, int) and float(value).is_integer():
        value = int(value)
    return f"{value} {number[2]}".strip() if number[2] else value


@st.composite
def cell_with_one_value_changed(draw) -> str:
    """The sample cell (with a simulation section) with one value replaced: a cell that is
    often still valid, with a value at or past the edge of what the cell file allows."""
    cell = yaml.safe_load(yaml.safe_dump(FULL_CELL))
    path = draw(st.sampled_from(LEAVES))
    holder = cell
    for key in path[:-1]:
        holder = holder[key]
    holder[path[-1]] = draw(near_the_limits(holder[path[-1]]) | VALUES)
    return yaml.safe_dump(cell, allow_unicode=True)


@st.composite
def random_document(draw) -> str:
    keys = st.sampled_from(sorted(FULL_CELL)) | st.text(max_size=8)
    document = draw(
        st.recursive(
            SCALARS,
            lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=6),
            max_leaves=25,
        )
    )
    return yaml.safe_dump(document, allow_unicode=True)


@pytest.fixture(scope="module", autouse=True)
def short_trials():
    """Every trial of this module stops after TRIAL_S of simulated time."""
    real_trial = verifier.trial.verify.trial

    def trial(*args, **kwargs):
        kwargs["until_s"] = TRIAL_S
        return real_trial(*args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(verifier.trial.verify, "trial", trial)
        yield


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A tree built from samples/cell.yaml, and a folder for the files of each example."""
    krc = tmp_path_factory.mktemp("built") / "KRC"
    result = invoke("build", SAMPLES / "cell.yaml", "-o", krc)
    assert result.exit_code == 0, result.output
    return krc, tmp_path_factory.mktemp("examples"), itertools.count()


# How a verdict names the program's runtime error (where it stopped), as `krlgen run` does.
RUNTIME_ERROR = r"^(\S+\.(src|dat|sub):\d+:\d+: )?error: \S"


def verify(*args) -> Result:
    """`krlgen verify ARGS...` in-process; an exception ends it as click's Result, not the test."""
    return invoke("verify", *args, catch_exceptions=True)


def assert_clear_ending(result, files: list) -> None:
    """Exit 1 with a verdict, or exit 2 with `file:line:col: error:` (`file:line:` for a program
    that cannot start) naming one of `files`. An exception fails, with its traceback."""
    code = exit_code_of(result)
    event(f"exit {code}")
    lines = result.stderr.splitlines()
    if code == 2:
        assert lines[-1] == "krlgen verify: nothing verified", result.stderr
        named = "|".join(re.escape(str(f)) for f in files)
        pattern = rf"^({named})\S*?(:\d+){{0,2}}: error: \S"
        assert any(re.match(pattern, line) for line in lines[:-1]), result.stderr
    else:  # a trial cut at TRIAL_S cannot pick the cable, so the verdict fails it: exit 1
        assert code == 1, (code, result.output)
        assert result.stdout.startswith("outcome: "), result.stdout
        for line in lines:
            assert line.startswith("note: ") or re.match(RUNTIME_ERROR, line), line


SETTINGS = settings(
    max_examples=examples(30), deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@SETTINGS
@given(mutated_cell())
def test_a_mutated_cell_file_ends_in_a_verdict_or_a_clear_error(built, text):
    krc, examples, count = built
    cell = examples / f"cell-{next(count)}.yaml"
    cell.write_text(text, encoding="utf-8", errors="surrogatepass")
    assert_clear_ending(verify(krc, "--cell", cell), [cell, krc])


@SETTINGS
@given(cell_with_one_value_changed())
def test_a_cell_with_a_value_at_or_past_its_limits_ends_in_a_verdict_or_a_clear_error(built, text):
    krc, examples, count = built
    cell = examples / f"cell-{next(count)}.yaml"
    cell.write_text(text, encoding="utf-8")
    assert_clear_ending(verify(krc, "--cell", cell), [cell, krc])


@settings(max_examples=examples(25), deadline=None)
@given(random_document() | st.binary(max_size=200).map(lambda b: b.decode("latin-1")))
def test_a_random_document_as_the_cell_file_is_a_clear_error(built, text):
    krc, examples, count = built
    cell = examples / f"cell-{next(count)}.yaml"
    cell.write_text(text, encoding="utf-8")
    result = verify(krc, "--cell", cell)
    assert exit_code_of(result) == 2, result.output
    assert_clear_ending(result, [cell])


def tree_with(built, src: bytes = SRC, dat: bytes = DAT):
    """A copy of the built tree (a new folder each time: verify keeps parsed trees by folder)
    with these program files."""
    krc, examples, count = built
    tree = examples / f"KRC-{next(count)}"
    shutil.copytree(krc, tree)
    (tree / "R1" / "Program" / "PICK_DLO.src").write_bytes(src)
    (tree / "R1" / "Program" / "PICK_DLO.dat").write_bytes(dat)
    return tree


@SETTINGS
@given(mutated(SRC))
def test_a_tree_with_a_mutated_program_ends_in_a_verdict_or_a_clear_error(built, data):
    tree = tree_with(built, src=data)
    assert_clear_ending(verify(tree), [tree / "R1" / "Program" / "PICK_DLO.src"])


@settings(max_examples=examples(20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(DAT))
# Found by this test: the error named the .src without a line, not the .dat and its line.
@example(DAT.replace(b"SIGNAL B1_IN $IN[17]", b"SIGNAL B1_IN IN[17]"))
def test_a_tree_with_a_mutated_data_list_ends_in_a_verdict_or_a_clear_error(built, data):
    tree = tree_with(built, dat=data)
    assert_clear_ending(verify(tree), [tree / "R1" / "Program" / "PICK_DLO.dat"])
