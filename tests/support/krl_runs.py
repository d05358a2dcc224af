"""Run KRL given as text on the controller model, and read the data lists it leaves."""

from __future__ import annotations

from pathlib import Path

from verifier.controller.krc import HOME, Controller
from verifier.krl.program_tree import load_tree


def controller_for(folder: Path, files: dict[str, str], **options) -> Controller:
    """Write `files` ({name: text}) into `folder` and load them on a fresh controller."""
    for name, text in files.items():
        (folder / name).write_bytes(text.replace("\n", "\r\n").encode("latin-1"))
    tree = load_tree([folder])
    assert not tree.syntax_errors, [str(e) for e in tree.syntax_errors]
    return Controller(tree, axes=options.pop("axes", HOME), **options)


def run_text(
    folder: Path,
    src: str,
    dat: str | None = None,
    name: str = "PROG",
    until_s: float = 20.0,
    inputs: list[tuple[float, int, bool]] = (),
    extra: dict[str, str] | None = None,
    **options,
):
    """Run module `name` given as text; returns (controller, result)."""
    files = {f"{name}.src": src}
    if dat is not None:
        files[f"{name}.dat"] = dat
    files.update(extra or {})
    controller = controller_for(folder, files, **options)
    for at, index, value in inputs:
        controller.set_input(index, value, at)
    result = controller.run(name, (), until_s)
    return controller, result


def data(controller: Controller, name: str):
    """The final value of a data-list variable (JSON form)."""
    return controller.data_lists()[name.upper()]
