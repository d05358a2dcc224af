"""Bytes as they come off controllers: encodings, line ends, tabs, long lines."""

from __future__ import annotations

import pytest

from verifier.krl import ast
from verifier.krl.parser import decode_source, parse_file, parse_text

_LATIN1_COMMENT = "DEF T()\n;Pr\xfcfe die Greiferstellung \xb0\nX=1\nEND\n"


def body_of(module: ast.Module) -> tuple[ast.Statement, ...]:
    return module.routines[0].body


def test_utf8_without_bom(tmp_path):
    path = tmp_path / "T.src"
    path.write_bytes(_LATIN1_COMMENT.encode("utf-8"))
    assert len(body_of(parse_file(path))) == 1


def test_utf8_with_bom_keeps_positions(tmp_path):
    path = tmp_path / "T.src"
    path.write_bytes(b"\xef\xbb\xbf" + b"DEF T()\nX=1\nEND\n")
    module = parse_file(path)
    assert (module.routines[0].line, module.routines[0].column) == (1, 1)


def test_windows_1252_bytes_are_decoded(tmp_path):
    path = tmp_path / "T.src"
    path.write_bytes(_LATIN1_COMMENT.replace("\xb0", "\u20ac").encode("cp1252"))
    assert len(body_of(parse_file(path))) == 1


def test_bytes_undefined_in_windows_1252_fall_back_to_latin1():
    assert decode_source(b";\x81\x8d\x90\xff") == ";\x81\x8d\x90\xff"


def test_latin1_string_contents_survive():
    text = decode_source('DEF T()\nMSG[]="Gr\xf6\xdfe"\nEND\n'.encode("latin-1"))
    (assign,) = body_of(parse_text(text, "t.src"))
    assert assign.value.value == "Gr\xf6\xdfe"


@pytest.mark.parametrize("newline", ["\r\n", "\n", "\r"])
def test_line_ends_crlf_lf_and_cr(newline):
    text = newline.join(["DEF T()", "X=1", "", "Y=2", "END", ""])
    stmts = body_of(parse_text(text, "t.src"))
    assert [(s.line, s.target.name) for s in stmts] == [(2, "X"), (4, "Y")]


def test_mixed_line_ends(tmp_path):
    path = tmp_path / "T.src"
    path.write_bytes(b"&ACCESS RVP\r\nDEF T()\nX=1\r\n;c\nY=2\r\nEND")
    stmts = body_of(parse_file(path))
    assert [s.line for s in stmts] == [3, 5]


def test_no_final_newline_after_end_and_enddat():
    assert parse_text("DEF T()\nEND", "t.src").routines
    assert parse_text("DEFDAT T\nINT I=1\nENDDAT", "t.dat").datalist.items


def test_comment_on_the_last_line_without_newline():
    assert parse_text("DEF T()\nEND ;done", "t.src").routines


def test_tabs_are_whitespace_and_count_one_column():
    (assign,) = body_of(parse_text("DEF T()\n\tX\t=\t1\nEND\n", "t.src"))
    assert (assign.line, assign.column, assign.value.column) == (2, 2, 6)


def test_lines_over_1000_characters():
    items = ", ".join(f"E{i % 6 + 1} {i}.5" for i in range(200))
    module = parse_text(f"DEFDAT T\nDECL E6AXIS P={{{items}}}\nENDDAT\n", "t.dat")
    (decl,) = module.datalist.items
    assert len(decl.items[0].init.items) == 200


def test_parse_file_names_the_module_after_the_path(tmp_path):
    path = tmp_path / "T.src"
    path.write_bytes(b"DEF T()\r\nEND\r\n")
    assert parse_file(path).file == str(path)
