"""The E1 sweep of the sample cell as a golden file: 100 trials at each of four scan velocities
give exactly the JSON they gave when the file was written, so a change that was meant to keep the
behaviour (a refactoring) shows at once if it did not. After a deliberate change of the model,
regenerate it with KRLGEN_UPDATE_GOLDEN=1 and explain the difference in the commit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from support import ROOT, SAMPLES

GOLDEN = ROOT / "tests" / "golden" / "sweep_cell_seed1.json"
KRLGEN = str(Path(sys.executable).parent / "krlgen")
SWEEP = ["--trials", "100", "--seed", "1", "--vary", "skill.v_scan=0.2,0.4,0.6,0.8", "--json"]


@pytest.mark.slow
def test_the_e1_sweep_of_the_sample_cell_gives_the_golden_json(tmp_path):
    krc = tmp_path / "KRC"
    subprocess.run([KRLGEN, "build", SAMPLES / "cell.yaml", "-o", krc], check=True, timeout=60)
    result = subprocess.run(
        [KRLGEN, "verify", krc, *SWEEP, "--jobs", "2"],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    if os.environ.get("KRLGEN_UPDATE_GOLDEN"):
        GOLDEN.write_text(result.stdout, encoding="utf-8")
    assert json.loads(result.stdout) == json.loads(GOLDEN.read_text(encoding="utf-8"))
    # exit 1 exactly when a trial failed silently or broke a safety property (it crashes none)
    conditions = json.loads(result.stdout)["conditions"]
    failed = any(
        c["silent_failures"] or any(p["broken"] for p in c["properties"].values())
        for c in conditions
    )
    assert result.returncode == (1 if failed else 0), result.stderr
