"""Check KRL given as text, the way `krlgen check` does: the static checks of a module or a tree."""

from __future__ import annotations

from pathlib import Path

from verifier.krl.checks import check_tree
from verifier.krl.program_tree import load_tree


def check_files(folder: Path, files: dict[str, str | bytes], profile: str = "krc1"):
    """Write `files` ({name: text or bytes}) into `folder` and return the findings of the tree."""
    for name, content in files.items():
        data = content.encode("latin-1") if isinstance(content, str) else content
        (folder / name).write_bytes(data)
    tree = load_tree([folder])
    assert not tree.syntax_errors, [str(e) for e in tree.syntax_errors]
    return check_tree(tree, profile)


def check_program(src: str, dat: str | None = None, profile: str = "krc1", name: str = "PROG"):
    """The findings of one module given as text (a temporary folder holds it)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        files = {f"{name}.src": src}
        if dat is not None:
            files[f"{name}.dat"] = dat
        return check_files(Path(tmp), files, profile)
