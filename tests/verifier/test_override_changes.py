"""The operator's override keys (issue 28): an override change at a time sets $OV_PRO then, the
path's rate follows, and the change is an event; stimulus files and scenarios give them."""

from __future__ import annotations

import pytest

from support.krl_runs import data, run_text
from verifier.controller.krc import Controller
from verifier.krl.program_tree import load_tree

LIN_100 = """DEF PROG()
  DECL E6POS P
  $BASE=$NULLFRAME
  $TOOL=$NULLFRAME
  $VEL.CP=0.5
  $ACC.CP=2.0
  P=$POS_ACT
  P.X=P.X+100.0
  LIN P
  WAIT SEC 0
  OV_SEEN=$OV_PRO
END
"""
DAT = "DEFDAT PROG\nDECL INT OV_SEEN=0\nENDDAT\n"
START = (0.0, -90.0, 100.0, 0.0, 40.0, 0.0)


def lin_end(tmp_path, **options) -> tuple[float, list[dict], int]:
    controller, result = run_text(tmp_path, LIN_100, DAT, axes=START, until_s=30.0, **options)
    assert result.status == "ok", result.error
    end = next(e["t"] for e in result.events if e["kind"] == "motion_end")
    return end, result.events, data(controller, "OV_SEEN")


def test_raising_the_override_mid_motion_speeds_up_the_rest_of_it(tmp_path):
    (tmp_path / "slow").mkdir()
    (tmp_path / "raised").mkdir()
    slow, _, _ = lin_end(tmp_path / "slow", override=10)
    raised, events, seen = lin_end(tmp_path / "raised", override=10, override_changes=((1.0, 100),))
    assert slow == pytest.approx(4.47, abs=0.05)  # ten times 0.447 s
    # a second at 10 % covers only part of the LIN; the rest goes at 100 %, far sooner
    assert 1.0 < raised < 2.0
    change = next(e for e in events if e["kind"] == "override")
    assert change["percent"] == 100 and change["t"] == pytest.approx(1.0, abs=0.012)
    assert seen == 100  # the program reads what the operator set


def test_a_change_after_the_end_changes_nothing_of_the_motion(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    plain, _, _ = lin_end(tmp_path / "a", override=50)
    late, _, seen = lin_end(tmp_path / "b", override=50, override_changes=((5.0, 20),))
    assert late == pytest.approx(plain, abs=1e-9)
    assert seen == 50  # read before the change came


def test_an_override_change_out_of_range_is_refused(tmp_path):
    (tmp_path / "PROG.src").write_text(LIN_100)
    (tmp_path / "PROG.dat").write_text(DAT)
    tree = load_tree(sorted(tmp_path.glob("PROG.*")))
    with pytest.raises(ValueError, match="override 120 at 1 s"):
        Controller(tree, axes=START, override_changes=((1.0, 120),))


def test_a_stimulus_file_takes_an_override_change(tmp_path, run_cli):
    (tmp_path / "PROG.src").write_text(LIN_100)
    (tmp_path / "PROG.dat").write_text(DAT)
    stimulus = tmp_path / "ops.yaml"
    stimulus.write_text("- {at: 0.5, override: 100}\n")
    ran = run_cli(
        "run", tmp_path / "PROG.src", "--override", "10", "--stimulus", stimulus, "--json"
    )
    assert ran.exit_code == 0, ran.output
    import json

    out = json.loads(ran.stdout)
    assert out["globals"]["OV_SEEN"] == 100
    assert any(e["kind"] == "override" and e["percent"] == 100 for e in out["events"])


def test_a_bad_override_in_a_stimulus_file_names_its_line(tmp_path, run_cli):
    (tmp_path / "PROG.src").write_text(LIN_100)
    (tmp_path / "PROG.dat").write_text(DAT)
    stimulus = tmp_path / "ops.yaml"
    stimulus.write_text("- {at: 0.5, override: 100}\n- {at: 1.0, override: 150}\n")
    ran = run_cli("run", tmp_path / "PROG.src", "--stimulus", stimulus)
    assert ran.exit_code == 2
    assert f"{stimulus}:2:" in ran.stderr
    assert "[1].override: must be a whole percentage 0..100, got 150" in ran.stderr
