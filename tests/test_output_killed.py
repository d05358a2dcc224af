"""`krlgen build` killed half-way over a good tree: the tree is the old one or the new one.

Each case builds samples/cable_c.yaml as a separate process over a tree built from
samples/cell.yaml, and the process sends itself a signal at one point of the build (patched into
krlgen's functions, so the point is exact). SIGTERM and SIGINT are held during the commit, so they
leave the old tree (before it) or the new one (during it). SIGKILL cannot be held: killed during
the commit, the program folder may hold some new files beside old ones, and the build is marked
interrupted; `krlgen verify` refuses such a tree and the next `krlgen build` finishes the
interrupted one before it starts.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from krlgen.generate.output import MANIFEST, interrupted_commit
from support import ROOT, SAMPLES
from support.cli import run_krlgen
from verifier.krl.program_tree import krl_files

OLD_CELL = SAMPLES / "cell.yaml"
NEW_CELL = SAMPLES / "cable_c.yaml"

# The child: patch krlgen so that it signals itself at POINT, then run `krlgen build`.
CHILD = r"""
import os, signal, sys
from pathlib import Path

# A Ctrl-C reaches krlgen as in a terminal even where this test runs with SIGINT ignored (a CI
# job started in the background inherits SIG_IGN, and Python then installs no handler).
signal.signal(signal.SIGINT, signal.default_int_handler)

import krlgen.generate.output as output
import krlgen.generate.render as render

point, signame, cell, out = sys.argv[1:]
out = Path(out)
fired = []
program_files_moved = []


def fire(at):
    if at == point and not fired:
        fired.append(at)
        os.kill(os.getpid(), getattr(signal, signame))


real_render = render.render_skill
def render_skill(*args, **kwargs):
    fire("before_render")
    return real_render(*args, **kwargs)
render.render_skill = render_skill

real_write = output._write_synced
def write_synced(path, data):
    real_write(path, data)
    fire("staged" if Path(path).name == "manifest.json" else "while_staging")
output._write_synced = write_synced

real_replace = os.replace
def replace(src, dst):
    dst = Path(dst)
    if dst.is_relative_to(out / "R1"):
        fire("between_program_files" if program_files_moved else "before_first_program_file")
        program_files_moved.append(dst)
    if dst == out / ".krlgen" / "manifest.json":
        fire("before_manifest")
    real_replace(src, dst)
    if dst == out / ".krlgen" / "manifest.json":
        fire("after_manifest")
output.os.replace = replace

from krlgen.cli import main
main(["build", cell, "-o", str(out)])
"""

BEFORE_COMMIT = ["before_render", "while_staging", "staged"]
IN_COMMIT = ["before_first_program_file", "between_program_files", "before_manifest"]
AFTER_COMMIT = ["after_manifest"]
# What the tree holds right after SIGKILL at a point of the commit.
KILLED_IN_COMMIT = {
    "before_first_program_file": "old",
    "between_program_files": "a mix",
    "before_manifest": "a mix",  # the new program files under the old manifest
}


def files_of(tree: Path) -> dict[str, bytes]:
    """The tree's files as krlgen and the controller see them: R1/ and the manifest."""
    return {
        p.relative_to(tree).as_posix(): p.read_bytes()
        for p in sorted(tree.rglob("*"))
        if p.is_file() and (p.is_relative_to(tree / "R1") or p == tree / MANIFEST)
    }


@pytest.fixture(scope="module")
def trees(tmp_path_factory):
    """The old tree (samples/cell.yaml) and what building samples/cable_c.yaml over it gives."""
    from click.testing import CliRunner

    from krlgen.cli import main

    base = tmp_path_factory.mktemp("trees")
    old, new = base / "old", base / "new"
    runner = CliRunner()
    assert runner.invoke(main, ["build", str(OLD_CELL), "-o", str(old)]).exit_code == 0
    shutil.copytree(old, new)
    assert runner.invoke(main, ["build", str(NEW_CELL), "-o", str(new)]).exit_code == 0
    old_files, new_files = files_of(old), files_of(new)
    assert set(old_files) == set(new_files)
    assert all(old_files[rel] != new_files[rel] for rel in old_files), "the cells must differ"
    return old, old_files, new_files


def build_killed_at(point: str, signame: str, tree: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", CHILD, point, signame, str(NEW_CELL), str(tree)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
        timeout=60,
    )


def state(tree: Path, old_files: dict, new_files: dict) -> str:
    files = files_of(tree)
    if files == old_files:
        return "old"
    if files == new_files:
        return "new"
    assert set(files) == set(old_files), "no file may be missing or added"
    assert all(files[rel] in (old_files[rel], new_files[rel]) for rel in files)
    return "a mix"


def expected_state(point: str, signame: str) -> str:
    if point in BEFORE_COMMIT:
        return "old"
    if signame == "SIGKILL" and point in IN_COMMIT:
        return KILLED_IN_COMMIT[point]
    return "new"  # SIGTERM and SIGINT wait until the commit is done


@pytest.mark.parametrize("signame", ["SIGKILL", "SIGTERM", "SIGINT"])
@pytest.mark.parametrize("point", BEFORE_COMMIT + IN_COMMIT + AFTER_COMMIT)
def test_a_build_killed_half_way_leaves_a_whole_tree_or_one_the_next_build_finishes(
    point, signame, trees, tmp_path, run_cli
):
    old, old_files, new_files = trees
    tree = tmp_path / "KRC"
    shutil.copytree(old, tree)
    proc = build_killed_at(point, signame, tree)

    if signame == "SIGINT":
        assert proc.returncode == 130, proc.stderr  # 128 + SIGINT, as a shell reports it
        assert proc.stderr.strip() == "krlgen build: interrupted"
    else:
        assert proc.returncode == -getattr(signal, signame), proc.stderr
    assert "Traceback" not in proc.stderr
    assert state(tree, old_files, new_files) == expected_state(point, signame)
    assert interrupted_commit(tree) == (signame == "SIGKILL" and point in IN_COMMIT)
    stray = [p for p in krl_files([tree])[0] if not p.is_relative_to(tree / "R1")]
    assert not stray, "staged files must not look like KRL files to `krlgen check DIR`"

    again = run_cli("build", OLD_CELL, "-o", tree)
    assert again.exit_code == 0, again.stderr
    assert files_of(tree) == old_files
    assert [p.name for p in (tree / ".krlgen").iterdir()] == ["manifest.json"]
    checked = run_cli("check", tree)
    assert checked.exit_code == 0 and "0 errors, 0 warnings" in checked.stderr, checked.stdout


def test_the_next_build_of_the_same_cell_finishes_an_interrupted_commit(trees, tmp_path, run_cli):
    old, _, new_files = trees
    tree = tmp_path / "KRC"
    shutil.copytree(old, tree)
    assert build_killed_at("between_program_files", "SIGKILL", tree).returncode == -9
    result = run_cli("build", NEW_CELL, "-o", tree)
    assert result.exit_code == 0, result.stderr
    assert "finished the build that was interrupted" in result.stdout
    assert files_of(tree) == new_files
    assert not interrupted_commit(tree)


def test_verify_refuses_a_tree_whose_build_was_interrupted(trees, tmp_path):
    old, _, _ = trees
    tree = tmp_path / "KRC"
    shutil.copytree(old, tree)
    assert build_killed_at("before_manifest", "SIGKILL", tree).returncode == -9
    proc = run_krlgen("verify", tree)  # the console script: a crash would show its traceback
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert lines[0].startswith(f"{tree / '.krlgen' / 'commit'}:1:1: error: "), proc.stderr
    assert "was killed while moving its files into place" in lines[0]
    assert lines[-1] == "krlgen verify: nothing verified", proc.stderr
    assert proc.stdout == ""
