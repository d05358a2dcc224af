"""check, run and verify read the controller tree and the cell file; they never write into them."""

from __future__ import annotations

import hashlib
import json

from support import SAMPLES


def snapshot(folder):
    return {
        p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_check_run_and_verify_leave_the_tree_and_the_cell_file_alone(tmp_path, run_cli):
    cell = tmp_path / "cell.yaml"
    cell.write_bytes((SAMPLES / "cell.yaml").read_bytes())
    tree = tmp_path / "KRC"
    assert run_cli("build", cell, "-o", tree).exit_code == 0
    before, cell_before = snapshot(tree), cell.read_bytes()
    program = tree / "R1" / "Program" / "PICK_DLO.src"
    # Each must run to its end (exit 0: no finding, the run ends ok, the cable is picked), or
    # the snapshot below would only show that a command that stopped early wrote nothing.
    checked = run_cli("check", tree)
    assert checked.exit_code == 0, checked.output
    ran = run_cli("run", program, "--cell", cell, "--json")
    assert ran.exit_code == 0 and json.loads(ran.stdout)["status"] == "ok", ran.output
    verified = run_cli("verify", tree, "--seed", "1", "--json")
    assert verified.exit_code == 0, verified.output
    assert json.loads(verified.stdout)["outcome"] == "S"
    swept = run_cli("verify", tree, "--trials", "2", "--jobs", "1", "--json")
    assert swept.exit_code == 0 and json.loads(swept.stdout)["trials"] == 2, swept.output
    assert snapshot(tree) == before
    assert cell.read_bytes() == cell_before
