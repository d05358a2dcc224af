"""The README and docs/ stay honest: docs/cell-file.md documents every key of the cell file, the
README every result code of the skill and a caller that works; the README fits a screen and no
relative link points nowhere."""

from __future__ import annotations

import re
import typing
from pathlib import Path

from pydantic import BaseModel

from krlgen.generate.render import RESULTS
from krlgen.model.cell import Cell, FrameSpec, Offset, Point, Tolerance
from support import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")
CELL_FILE_PAGE = (ROOT / "docs" / "cell-file.md").read_text(encoding="utf-8")
README_MAX_BYTES = 12 * 1024  # a README that fits a screen (issue 11)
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


def test_every_cell_key_has_a_row_in_the_cell_file_page():
    missing = [p for p in key_paths(Cell) if f"| `{p}` |" not in CELL_FILE_PAGE]
    assert not missing, f"docs/cell-file.md lacks {missing}"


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


def test_the_readme_fits_a_screen():
    size = len((ROOT / "README.md").read_bytes())
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes, more than {README_MAX_BYTES}"


def test_every_relative_link_in_the_readme_and_docs_points_at_something_that_exists():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    broken = [
        f"{page.relative_to(ROOT)}: ({target}) {why}"
        for page in pages
        for target in relative_links(page.read_text(encoding="utf-8"))
        if (why := link_problem(page, target))
    ]
    assert not broken, "\n".join(broken)


def test_the_link_check_finds_a_missing_file_and_a_missing_heading(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# Top\n\n## A `b` c\n", encoding="utf-8")
    text = (
        "[ok](page.md#a-b-c) [gone](nothing.md) [no heading](page.md#d) `[code](x.md)`"
        " [web](https://example.org)"
    )
    problems = {t: link_problem(page, t) for t in relative_links(text)}
    assert problems == {
        "page.md#a-b-c": None,
        "nothing.md": "no such file",
        "page.md#d": "no heading #d in page.md",
    }


# A markdown link or image, [text](target) or ![alt](target); code is cut out before.
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)
CODE = re.compile(rf"{FENCE.pattern}|`[^`\n]*`", re.MULTILINE | re.DOTALL)
HEADING = re.compile(r"^#+\s+(.*?)\s*$", re.MULTILINE)


def relative_links(markdown: str) -> list[str]:
    """The targets of the links and images in `markdown` that point into the repository."""
    targets = LINK.findall(CODE.sub("", markdown))
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t, re.IGNORECASE)]


def link_problem(page: Path, target: str) -> str | None:
    """Why `target`, a link on `page`, points nowhere; None when it points at a file (and, for a
    `file.md#heading` or `#heading` link, at a heading of that file)."""
    path, _, anchor = target.partition("#")
    file = (page.parent / path).resolve() if path else page
    if not file.exists():
        return "no such file"
    if (
        anchor
        and file.suffix == ".md"
        and anchor not in heading_anchors(file.read_text(encoding="utf-8"))
    ):
        return f"no heading #{anchor} in {file.name}"
    return None


def heading_anchors(markdown: str) -> set[str]:
    """The anchors GitHub gives the headings of `markdown`: lower case, punctuation dropped,
    spaces as hyphens, a repeated one numbered."""
    anchors: set[str] = set()
    for heading in HEADING.findall(FENCE.sub("", markdown)):
        slug = re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")
        anchor, n = slug, 0
        while anchor in anchors:
            n += 1
            anchor = f"{slug}-{n}"
        anchors.add(anchor)
    return anchors
