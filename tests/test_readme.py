"""The README documents every key of the cell file and every result code of the skill."""

from __future__ import annotations

import typing

from pydantic import BaseModel

from conftest import ROOT
from krlgen.generate.render import RESULTS
from krlgen.model.cell import Cell, FrameSpec, Offset, Point, Tolerance

README = (ROOT / "README.md").read_text(encoding="utf-8")
VALUE_SECTIONS = (FrameSpec, Point, Offset, Tolerance)  # documented as one value each


def key_paths(model: type[BaseModel], prefix: str = "") -> list[str]:
    paths = []
    for name, field in model.model_fields.items():
        path = f"{prefix}{name}"
        annotation = typing.get_origin(field.annotation) or field.annotation
        if (
            isinstance(annotation, type)
            and issubclass(annotation, BaseModel)
            and annotation not in VALUE_SECTIONS
        ):
            paths += key_paths(annotation, f"{path}.")
        else:
            paths.append(path)
    return paths


def test_every_cell_key_has_a_row_in_the_readme():
    missing = [p for p in key_paths(Cell) if f"| `{p}` |" not in README]
    assert not missing, f"README's cell file reference lacks {missing}"


def test_every_result_code_is_in_the_readme():
    for result in RESULTS:
        assert f"| {result.code} | `{result.name}` |" in README


def _block(start: str) -> str:
    i = README.index(start)
    return README[i : README.index("```", i)]


def test_the_readme_caller_example_checks_clean_and_picks_the_cable(tmp_path, run_cli):
    from conftest import SAMPLES
    from krlgen.generate.render import render_skill
    from krlgen.model.cell import load_cell

    for name, text in (
        ("CELL_MAIN.src", _block("DEF CELL_MAIN( )")),
        ("CELL_MAIN.dat", _block("DEFDAT CELL_MAIN")),
    ):
        (tmp_path / name).write_bytes(text.replace("\n", "\r\n").encode("ascii"))
    for rel, data in render_skill(load_cell(SAMPLES / "cell.yaml"), "cell.yaml").items():
        (tmp_path / rel.split("/")[-1]).write_bytes(data)
    checked = run_cli("check", tmp_path)
    assert checked.exit_code == 0 and "0 errors, 0 warnings" in checked.stderr
    ran = run_cli("run", tmp_path / "CELL_MAIN.src", "--cell", SAMPLES / "cell.yaml", "--json")
    assert ran.exit_code == 0
    import json

    assert json.loads(ran.stdout)["globals"]["PICK_RESULT"] == 1
