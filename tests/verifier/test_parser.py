"""The KRL parser: every construct of the language (lexis, modules, data, statements), and
krlgen's own files.

Snippets are written for these tests. Syntax errors are in test_syntax_errors.py, bytes and
line ends in test_source_bytes.py.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from verifier.krl import ast
from verifier.krl.parser import parse_text

REPO = Path(__file__).resolve().parents[2]


def routine(text: str) -> ast.Routine:
    """The one routine of `text` wrapped in DEF T() ... END."""
    return parse_text(f"DEF T()\n{text}\nEND\n", "t.src").routines[0]


def statements(text: str) -> tuple[ast.Statement, ...]:
    return routine(text).body


def statement(text: str) -> ast.Statement:
    (only,) = statements(text)
    return only


def expr(text: str) -> ast.Expr:
    stmt = statement(f"X={text}")
    assert isinstance(stmt, ast.Assign)
    return stmt.value


def datalist(text: str) -> tuple[ast.Declaration, ...]:
    return parse_text(f"DEFDAT D\n{text}\nENDDAT\n", "d.dat").datalist.items


# ---------------------------------------------------------------- files and routines


def test_headers_before_def_are_kept_with_keyword_and_value():
    module = parse_text(
        "&ACCESS RVO\n&REL 12\n&PARAM TEMPLATE = C:\\KRC\\Vorgabe\n"
        "&PARAM EDITMASK = *\n&COMMENT moves the part\n&USER kuka\n\n"
        "DEF T()\nEND\n",
        "t.src",
    )
    assert [(h.keyword, h.value) for h in module.headers] == [
        ("ACCESS", "RVO"),
        ("REL", "12"),
        ("PARAM", "TEMPLATE = C:\\KRC\\Vorgabe"),
        ("PARAM", "EDITMASK = *"),
        ("COMMENT", "moves the part"),
        ("USER", "kuka"),
    ]


def test_module_carries_file_name_and_positions():
    module = parse_text("\n\nDEF T()\n  X=1\nEND\n", "R1/Program/T.src")
    assert module.file == "R1/Program/T.src"
    (assign,) = module.routines[0].body
    assert (module.routines[0].line, module.routines[0].column) == (3, 1)
    assert (assign.line, assign.column) == (4, 3)
    assert (assign.value.line, assign.value.column) == (4, 5)


def test_several_routines_and_functions_in_one_file():
    module = parse_text(
        "DEF MAIN()\nEND\nDEF SUB()\nEND\nDEFFCT INT TWICE(N:IN)\n"
        "INT N\nRETURN(N*2)\nENDFCT\nGLOBAL DEF PUB()\nEND\n"
        "GLOBAL DEFFCT BOOL OK()\nRETURN TRUE\nENDFCT\n",
        "m.src",
    )
    assert [r.name for r in module.routines] == ["MAIN", "SUB", "TWICE", "PUB", "OK"]
    assert [r.return_type for r in module.routines] == [None, None, "INT", None, "BOOL"]
    assert [r.is_global for r in module.routines] == [False, False, False, True, True]


def test_parameters_with_and_without_in_out_and_array_mark():
    (r,) = parse_text("DEF T(A:IN, B :out, C, HEAD[]:OUT)\nEND\n", "t.src").routines
    assert [(p.name, p.is_array, p.mode) for p in r.params] == [
        ("A", False, "IN"),
        ("B", False, "OUT"),
        ("C", False, None),
        ("HEAD", True, "OUT"),
    ]


def test_declaration_section_comes_before_statements():
    r = routine("DECL INT I\nREAL R\nI=1\nR=2.0")
    assert [type(d) for d in r.declarations] == [ast.VarDecl, ast.VarDecl]
    assert [type(s) for s in r.body] == [ast.Assign, ast.Assign]


def test_lower_and_mixed_case_keywords():
    r = parse_text(
        "def t()\n  decl int i\n  If i==1 Then\n    halt\n  Else\n  endif\nEnd\n", "t.src"
    ).routines[0]
    (stmt,) = r.body
    assert isinstance(stmt, ast.If) and stmt.orelse == ()
    assert isinstance(stmt.body[0], ast.Halt)


def test_comments_and_fold_lines_are_ignored():
    r = routine(
        ";FOLD PTP HOME Vel=100 % DEFAULT;%{PE}%R 5.4.27,%MKUKATPBASIS,%CMOVE,%VPTP\n"
        "  ;fold inner ; %{E}%\n"
        'X=1 ; trailing comment with "quotes" and ; more\n'
        "  ; ENDFOLD\n;ENDFOLD (inner)\n\n;%{h}\nY=2"
    )
    assert [s.target.name for s in r.body] == ["X", "Y"]


# ---------------------------------------------------------------- declarations


def test_decl_may_be_omitted_for_any_type_and_system_names():
    r = routine("INT $X\nE6AXIS A\nDECL STOPMESS MLD\nBOOL F1, F2")
    assert [(d.type_name, [i.name for i in d.items], d.has_decl) for d in r.declarations] == [
        ("INT", ["$X"], False),
        ("E6AXIS", ["A"], False),
        ("STOPMESS", ["MLD"], True),
        ("BOOL", ["F1", "F2"], False),
    ]


def test_decl_global_and_global_decl_both_mean_global():
    items = datalist(
        "DECL GLOBAL INT A=1\nGLOBAL DECL INT B=2\nGLOBAL REAL C\nDECL GLOBAL CONST INT D=4"
    )
    assert [d.is_global for d in items] == [True, True, True, True]
    assert [d.is_const for d in items] == [False, False, False, True]


def test_arrays_declared_with_sizes_and_without():
    (d,) = routine("DECL REAL M[3,3], V[6]\nDECL CHAR HEAD[]").declarations[:1]
    assert [len(i.dims) for i in d.items] == [2, 1]
    head = routine("DECL CHAR HEAD[]").declarations[0].items[0]
    assert head.dims == (None,)


def test_struc_members_change_type_inside_the_list():
    (s,) = datalist("GLOBAL STRUC DATE_X INT CSEC, SEC, MIN, REAL F, CHAR NAME[24], DATE D")
    assert s.is_global and s.name == "DATE_X"
    assert [(m.type_name, m.name) for m in s.members] == [
        ("INT", "CSEC"),
        ("INT", "SEC"),
        ("INT", "MIN"),
        ("REAL", "F"),
        ("CHAR", "NAME"),
        ("DATE", "D"),
    ]


def test_enum_values_may_be_keywords():
    items = datalist("ENUM SW_ONOFF ON, OFF\nENUM CIRC_T BASE, PATH\nDECL SW_ONOFF S=#OFF")
    assert [e.values for e in items[:2]] == [("ON", "OFF"), ("BASE", "PATH")]
    assert items[2].items[0].init == ast.EnumLiteral(name="OFF", line=4, column=17)


def test_signal_single_and_group():
    one, group = datalist("SIGNAL B1 $IN[17]\nSIGNAL CODE $OUT[25] TO $OUT[32]")
    assert one.name == "B1" and one.end is None
    assert isinstance(group.end, ast.Index) and group.end.indices[0].value == 32


def test_ext_prototypes_user_and_system_forms():
    r = routine(
        "EXT BAS (BAS_COMMAND :IN,REAL :IN )\nEXTFCT INT F(INT :OUT)\n"
        "EXTP ERR_RAISE (ERROR_T PERR :OUT )\n"
        "EXTFCTP INT STRLEN(CHAR STRVAR[2047] :IN)\nEXT NOARGS()"
    )
    keywords = [(d.keyword, d.name, d.return_type) for d in r.declarations]
    assert keywords == [
        ("EXT", "BAS", None),
        ("EXTFCT", "F", "INT"),
        ("EXTP", "ERR_RAISE", None),
        ("EXTFCTP", "STRLEN", "INT"),
        ("EXT", "NOARGS", None),
    ]
    strvar = r.declarations[3].params[0]
    assert (strvar.type_name, strvar.name, strvar.mode) == ("CHAR", "STRVAR", "IN")
    assert strvar.dims[0].value == 2047
    assert r.declarations[0].params[1] == ast.ExtParam(
        type_name="REAL", mode="IN", line=2, column=26
    )


def test_import_from_another_data_list():
    (d,) = routine("IMPORT INT LOC IS /R1/PICK_DLO..PICK_RESULT").declarations
    assert (d.type_name, d.name, d.path) == ("INT", "LOC", "/R1/PICK_DLO..PICK_RESULT")


def test_channel_declaration():
    (c,) = datalist("CHANNEL :SER_1 :SER_1 $PSER_1")
    assert (c.name, c.interface, c.parameter.name) == ("SER_1", "SER_1", "$PSER_1")


# ---------------------------------------------------------------- data lists


def test_defdat_public_with_initial_values_and_init_lines():
    module = parse_text(
        "&ACCESS RVP\nDEFDAT CELL PUBLIC\nDECL INT COUNT=0\n"
        "DECL E6POS XP1={X 1.0,Y -2.5,Z 3.0,A 0.0,B 90.0,C 0.0,S 2,T 10}\n"
        'GLOBAL CHAR DEV[30]\nDEV[]="GRIPPER"\n'
        'P[1]={OUT 2,PKG[] "P00",ERR 10}\nENDDAT',
        "cell.dat",
    )
    dat = module.datalist
    assert (dat.name, dat.is_public) == ("CELL", True)
    count, xp1, _dev, dev_init, p1 = dat.items
    assert count.items[0].init.value == 0
    assert [i.name for i in xp1.items[0].init.items][:3] == ["X", "Y", "Z"]
    assert isinstance(dev_init, ast.DataInit) and dev_init.value.value == "GRIPPER"
    assert dev_init.target.indices == (None,)
    assert [(i.name, i.is_string) for i in p1.value.items] == [
        ("OUT", False),
        ("PKG", True),
        ("ERR", False),
    ]


def test_defdat_without_public():
    dat = parse_text(
        "DEFDAT $CONFIG\nINT DEF_ADVANCE=3\n$SOFTN_END[1]=-185.000\nENDDAT\n", "$config.dat"
    ).datalist
    assert (dat.name, dat.is_public) == ("$CONFIG", False)
    assert dat.items[1].value == ast.UnaryOp(
        op="-",
        operand=ast.RealLiteral(value=185.0, text="185.000", line=3, column=16),
        line=3,
        column=15,
    )


def test_hex_sequences_inside_strings_are_decoded():
    (d,) = datalist("DECL CHAR MSG[8]\nMSG[]=\"T1'H0D''H0A'\"")[1:]
    assert d.value.text == "T1'H0D''H0A'"
    assert d.value.value == "T1\r\n"


def test_backslash_in_a_string_is_a_plain_character():
    value = expr('"C:\\TEMP\\N"')
    assert value.value == "C:\\TEMP\\N"


# ---------------------------------------------------------------- statements


def test_if_with_and_without_else():
    plain, with_else = statements("IF A THEN\nX=1\nENDIF\nIF A THEN\nX=1\nELSE\nX=2\nY=3\nENDIF")
    assert plain.orelse is None and len(plain.body) == 1
    assert len(with_else.orelse) == 2


def test_switch_with_cases_and_default():
    s = statement("SWITCH MODE\nCASE 1\nX=1\nCASE 2, 3\nCASE #T1\nX=3\nDEFAULT\nHALT\nENDSWITCH")
    assert [len(c.values) for c in s.cases] == [1, 2, 1]
    assert isinstance(s.default[0], ast.Halt)


def test_switch_without_default():
    assert statement("SWITCH M\nCASE 1\nENDSWITCH").default is None


def test_for_with_and_without_step():
    up, down = statements("FOR I=1 TO 10\nENDFOR\nFOR I = 10 TO 1 STEP -1\nX=I\nENDFOR")
    assert up.step is None and up.variable == "I"
    assert down.step == ast.UnaryOp(
        op="-", operand=ast.IntLiteral(value=1, text="1", line=4, column=23), line=4, column=22
    )


def test_while_repeat_loop_and_exit():
    w, r, loop = statements(
        "WHILE A\nX=1\nENDWHILE\nREPEAT\nX=2\nUNTIL (X>1) AND B\nLOOP\nEXIT\nENDLOOP"
    )
    assert isinstance(w, ast.While) and isinstance(r.condition, ast.BinaryOp)
    assert isinstance(loop.body[0], ast.Exit)


def test_goto_and_label():
    label, goto = statements("AGAIN:\nGOTO AGAIN")
    assert label == ast.Label(name="AGAIN", line=2, column=1)
    assert goto.label == "AGAIN"


def test_wait_for_and_wait_sec():
    wait_for, wait_sec = statements("WAIT FOR  $IN[3]==FALSE\nwait sec 0.5")
    assert isinstance(wait_for.condition, ast.BinaryOp)
    assert wait_sec.seconds.value == 0.5


def test_halt_continue_resume_return():
    stmts = statements("HALT\nCONTINUE\nRESUME\nRETURN")
    assert [type(s) for s in stmts] == [ast.Halt, ast.Continue, ast.Resume, ast.Return]


def test_return_with_value_in_parentheses_or_bare():
    r = parse_text("DEFFCT INT F()\nRETURN(1)\nReturn 2\nENDFCT\n", "f.src").routines[0]
    assert [s.value.value for s in r.body] == [1, 2]


def test_pulse():
    p = statement("PULSE($OUT[5], TRUE, 0.2)")
    assert p.level.value is True and p.seconds.value == 0.2


def test_calls_with_omitted_arguments():
    call = statement('MSGDIALOG(RET, TXT[], ,,,"Ok",,)').call
    assert call.name == "MSGDIALOG"
    assert [type(a).__name__ if a else None for a in call.args] == [
        "Name",
        "Index",
        None,
        None,
        None,
        "StringLiteral",
        None,
        None,
    ]


def test_call_without_arguments_has_none():
    assert statement("ALIGN()").call.args == ()


def test_channel_argument():
    call = statement("COPEN(:SER_3, HANDLE)").call
    assert call.args[0] == ast.Channel(name="SER_3", line=2, column=8)


def test_cast_to_and_confirm_as_statements():
    cast, confirm = statements("CAST_TO(BUF[], OFS, X, Y)\nCONFIRM 0")
    assert cast.call.name == "CAST_TO" and len(cast.call.args) == 4
    assert confirm.value.value == 0


def test_trigger_when_distance_with_and_without_prio():
    a, b = statements(
        "TRIGGER WHEN DISTANCE=0 DELAY=20 DO $OUT[2]=TRUE\n"
        "TRIGGER WHEN DISTANCE=1 DELAY=-10 DO MARK(3) PRIO=-1"
    )
    assert (a.reference, a.priority) == ("DISTANCE", None)
    assert isinstance(a.action, ast.Assign)
    assert isinstance(b.action, ast.CallStatement) and isinstance(b.priority, ast.UnaryOp)


def test_trigger_when_path():
    t = statement("TRIGGER WHEN PATH=-35 ONSTART DELAY=0 DO GLUE_ON() PRIO=5")
    assert (t.reference, t.onstart, t.priority.value) == ("PATH", True, 5)


def test_anin_and_anout_on_off():
    ain, aoff, out, ooff = statements(
        "ANIN ON V = 0.5 * $ANIN[1] + 2\nANIN OFF $ANIN[1]\n"
        "ANOUT ON $ANOUT[2] = 0.1 * $VEL_ACT DELAY=0.05 MINIMUM=0.1 MAXIMUM=0.9\n"
        "ANOUT OFF $ANOUT[2]"
    )
    assert ain.value is not None and aoff.value is None
    assert (out.delay.value, out.minimum.value, out.maximum.value) == (0.05, 0.1, 0.9)
    assert ooff.value is None


def test_interrupt_decl_local_and_global():
    local, glob = statements(
        "INTERRUPT DECL 21 WHEN B1_IN DO ON_B1()\n"
        "GLOBAL INTERRUPT DECL 3 WHEN $STOPMESS==TRUE DO IR_STOPM ( )"
    )
    assert (local.is_global, local.number.value, local.handler.name) == (False, 21, "ON_B1")
    assert glob.is_global and glob.handler.args == ()


def test_interrupt_number_from_a_variable():
    decl = statement("INTERRUPT DECL IR_NR WHEN $FLAG[F_NR] DO SLOW_DOWN()")
    assert decl.number == ast.Name(name="IR_NR", line=2, column=16)


def test_interrupt_on_off_enable_disable_with_and_without_number():
    stmts = statements(
        "INTERRUPT ON 21\nINTERRUPT OFF\nINTERRUPT ENABLE 3\ninterrupt disable IR_NR"
    )
    assert [s.action for s in stmts] == ["ON", "OFF", "ENABLE", "DISABLE"]
    assert stmts[1].number is None


def test_brake_and_brake_f():
    stmts = statements("BRAKE\nBRAKE F\nbrake ff")
    assert [s.mode for s in stmts] == ["", "F", "FF"]


# ---------------------------------------------------------------- motion


def test_ptp_lin_circ_with_approximation():
    ptp, lin, circ = statements(
        "PTP HOME C_PTP C_DIS\nLIN P1 C_VEL\nCIRC AUX, {X 10, Y 5} , CA 90.0 C_ORI"
    )
    assert (ptp.kind, ptp.approximation) == ("PTP", ("C_PTP", "C_DIS"))
    assert lin.approximation == ("C_VEL",)
    assert len(circ.targets) == 2 and circ.circ_angle.value == 90.0


def test_approximation_written_twice_is_kept_twice():
    assert statement("LIN P1 C_DIS C_DIS").approximation == ("C_DIS", "C_DIS")


def test_rel_motions_with_base_or_tool():
    ptp, lin, circ = statements(
        "PTP_REL {A1 10}\nLIN_REL {X 100} C_DIS #TOOL\nCIRC_REL {X 1}, {X 2} #BASE"
    )
    assert [m.kind for m in (ptp, lin, circ)] == ["PTP_REL", "LIN_REL", "CIRC_REL"]
    assert (ptp.frame, lin.frame, circ.frame) == (None, "TOOL", "BASE")


def test_motion_target_with_geometric_operator():
    lin = statement("LIN $POS_ACT:{X 0,Y 0,Z 10,A 0,B 0,C 0}")
    assert lin.targets[0].op == ":"


def test_spline_motions_with_with_clause():
    sptp, slin, scirc, rel = statements(
        "SPTP XP1 WITH $VEL_AXIS[1]=SVEL_JOINT(100.0), $TOOL=STOOL2(FP1)\n"
        "SLIN XP2 WITH $VEL=SVEL_CP(2.0, , LCPDAT1) C_SPL\n"
        "SCIRC XP3, XP4 C_SPL\nSLIN_REL {X 10}"
    )
    assert [m.kind for m in (sptp, slin, scirc, rel)] == ["SPTP", "SLIN", "SCIRC", "SLIN_REL"]
    vel, tool = sptp.with_assignments
    assert (vel.target.value.name, tool.target.name) == ("$VEL_AXIS", "$TOOL")
    assert slin.approximation == ("C_SPL",)
    assert slin.with_assignments[0].value.args[1] is None


# ---------------------------------------------------------------- expressions


def test_relational_operators_bind_weaker_than_and():
    e = expr("A > 5 AND B < 3")
    # KRL: A > (5 AND B) < 3, left-associative
    assert e.op == "<" and e.left.op == ">" and e.left.right.op == "AND"


def test_precedence_ladder_of_krl():
    e = expr("A OR B EXOR C AND D + E * F : G")
    assert e.op == "OR"
    assert e.right.op == "EXOR"
    assert e.right.right.op == "AND"
    assert e.right.right.right.op == "+"
    assert e.right.right.right.right.op == "*"
    assert e.right.right.right.right.right.op == ":"


def test_not_binds_tighter_than_geometric_and_unary_minus_tightest():
    e = expr("NOT A : B")
    assert e.op == ":" and e.left.op == "NOT"
    neg = expr("-X*2")
    assert neg.op == "*" and neg.left.op == "-"


def test_bit_operators():
    e = expr("(MASK B_AND I) B_OR B_NOT 5 B_EXOR 1")
    assert e.op == "B_OR" and e.left.op == "B_AND"
    assert e.right.op == "B_EXOR" and e.right.left.op == "B_NOT"


def test_parentheses_override_precedence():
    e = expr("(A > 5) AND (B < 3)")
    assert e.op == "AND" and e.left.op == ">"


def test_int_hex_binary_real_literals():
    assert [expr(t).value for t in ("42", "'H1F'", "'hff'", "'B1010'")] == [42, 31, 255, 10]
    assert [expr(t).value for t in ("1.5", "2.", ".5", "1.0E-3", "6E5")] == [
        1.5,
        2.0,
        0.5,
        0.001,
        600000.0,
    ]


def test_bool_and_enum_literals():
    assert expr("true").value is True and expr("FALSE").value is False
    assert expr("#INITMOV") == ast.EnumLiteral(name="INITMOV", line=2, column=3)


def test_members_indices_and_empty_indices():
    e = expr("$PRO_IP.SI01.NAME[]")
    assert isinstance(e, ast.Index) and e.indices == (None,)
    assert e.value.member == "NAME" and e.value.value.member == "SI01"
    assert expr("A[,]").indices == (None, None)
    assert expr("M[1,]").indices[1] is None


def test_keywords_as_structure_members():
    names = [expr(f"S.{m}").member for m in ("SEC", "PATH", "ON", "OFF", "BASE", "IN", "DELAY")]
    assert names == ["SEC", "PATH", "ON", "OFF", "BASE", "IN", "DELAY"]


def test_aggregates_with_type_prefix_nesting_strings_and_enums():
    e = expr('{E6POS: X 1, AX {A1 10.0, A2 -90}, PKG[] "P00", IPO_FRAME #BASE}')
    assert e.type_name == "E6POS"
    assert [i.name for i in e.items] == ["X", "AX", "PKG", "IPO_FRAME"]
    assert isinstance(e.items[1].value, ast.Aggregate)
    assert e.items[2].is_string and e.items[3].value.name == "BASE"


def test_function_calls_in_expressions():
    e = expr("SQRT((P.X-Q.X)*(P.X-Q.X))+ABS(-1)")
    assert e.op == "+" and e.left.name == "SQRT" and e.right.args[0].op == "-"


def test_unary_minus_inside_index():
    e = expr("$IN[PGNO*(-1)]")
    assert e.indices[0].right.op == "-"


def test_soft_keywords_are_names_where_no_keyword_is_expected():
    r = routine("DECL INT SEC, PRIO, DELAY\nDELAY=5\nX=SEC+PRIO\nWAIT SEC SEC\nDISTANCE=PATH")
    assert [i.name for i in r.declarations[0].items] == ["SEC", "PRIO", "DELAY"]
    assert r.body[2].seconds.name == "SEC"
    assert (r.body[3].target.name, r.body[3].value.name) == ("DISTANCE", "PATH")


def _walk(value):
    if isinstance(value, tuple):
        for item in value:
            yield from _walk(item)
    elif dataclasses.is_dataclass(value):
        yield value
        for f in dataclasses.fields(value):
            yield from _walk(getattr(value, f.name))


def test_tree_holds_only_positioned_nodes_and_plain_values():
    module = parse_text(_EVERY_CONSTRUCT, "all.src")
    nodes = list(_walk(module))
    assert len(nodes) > 150
    for node in nodes:
        assert isinstance(node, ast.Node) and node.line >= 1 and node.column >= 1
        for f in dataclasses.fields(node):
            value = getattr(node, f.name)
            # exact types: a lark Token is a str subclass and must not leak into the tree
            for item in value if isinstance(value, tuple) else (value,):
                assert isinstance(item, (ast.Node, tuple)) or type(item) in (
                    str,
                    int,
                    float,
                    bool,
                    type(None),
                ), f.name


_EVERY_CONSTRUCT = """&ACCESS RVP
DEF ALL(A:IN, B[]:OUT, C)
  DECL GLOBAL INT I, M[2,3]
  GLOBAL DECL CONST REAL R=1.5
  STRUC PAIR INT P, Q, REAL W[2]
  ENUM MODE M_A, M_B
  SIGNAL S1 $IN[1] TO $IN[4]
  EXT SUB(INT :IN, CHAR[] :OUT)
  EXTFCTP BOOL OK(CHAR V[10] :IN)
  IMPORT INT X IS /R1/OTHER..X
  CHANNEL :SER_1 :SER_1 $PSER_1
  I = -'H1F' + 'B10' * 2.5E1 : {FRAME: X 1, P[] "S", E #M_A, N {A 1}}
  IF NOT A AND B[1,] OR C == TRUE THEN
    LBL:
  ELSE
    GOTO LBL
  ENDIF
  SWITCH I
  CASE 1, 2
    EXIT
  DEFAULT
    CONTINUE
  ENDSWITCH
  FOR I = 1 TO 3 STEP 2
    WHILE FALSE
      REPEAT
        LOOP
          HALT
        ENDLOOP
      UNTIL TRUE
    ENDWHILE
  ENDFOR
  WAIT FOR $IN[1]
  WAIT SEC 0.1
  PULSE($OUT[1], TRUE, 0.1)
  CONFIRM 0
  SUB(I, ,)
  COPEN(:SER_1, I)
  TRIGGER WHEN DISTANCE=1 DELAY=0 DO $OUT[1]=TRUE PRIO=2
  TRIGGER WHEN PATH=-5 ONSTART DELAY=0 DO SUB(1)
  ANIN ON R = 1.0 * $ANIN[1]
  ANIN OFF $ANIN[1]
  ANOUT ON $ANOUT[1] = R DELAY=0.1 MINIMUM=0 MAXIMUM=1
  ANOUT OFF $ANOUT[1]
  GLOBAL INTERRUPT DECL 5 WHEN $IN[2] DO SUB(1, "T")
  INTERRUPT ON 5
  BRAKE F
  RESUME
  PTP_REL {A1 1} C_PTP C_DIS
  LIN_REL {X 1} #TOOL
  CIRC P1, P2, CA 10 C_ORI
  SLIN P3 WITH $VEL.CP=0.1, $TOOL=T C_SPL
  RETURN
END
DEFFCT INT F()
  RETURN 1
ENDFCT
"""


# ---------------------------------------------------------------- krlgen's own files


def _generated_files() -> dict[str, bytes]:
    from krlgen.generate.render import render_skill
    from krlgen.model.cell import load_cell

    files = {}
    for cell_file in sorted((REPO / "samples").glob("*.yaml")):
        for path, data in render_skill(load_cell(cell_file), cell_file.name).items():
            files[f"{cell_file.stem}/{path}"] = data
    return files


def test_every_sample_cell_renders_files_that_parse(tmp_path):
    from verifier.krl.parser import parse_file

    files = _generated_files()
    assert any(name.endswith("PICK_DLO.src") for name in files)
    for name, data in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        module = parse_file(path)
        if name.endswith(".src"):
            assert module.routines[0].name == "PICK_DLO"
        else:
            assert module.datalist.name == "PICK_DLO" and module.datalist.is_public


def test_generated_programs_take_the_fast_parser():
    # What makes `check` and every trial's start fast (bench/parse_speed.py measures it): the
    # generated files never fall back to the LALR grammar. A wall-clock bound here depended on
    # how busy the machine was.
    from verifier.krl import fast_parser
    from verifier.krl.parser import decode_source, normalise_source

    for name, data in _generated_files().items():
        source = normalise_source(decode_source(data))
        assert fast_parser.parse(source) is not None, f"{name} falls back to the grammar"


@pytest.mark.parametrize(
    "text",
    [
        "DEF T()\nEND",
        "DEFDAT T\nENDDAT",
        "DEF T()\nX=1\nEND\n\n\n",
    ],
)
def test_minimal_modules(text):
    module = parse_text(text, "t")
    assert module.routines or module.datalist


def test_walk_visits_every_node_in_source_order_even_a_thousand_levels_deep():
    text = "DEF DEEP()\n" + "IF TRUE THEN\n" * 1000 + "A=1\n" + "ENDIF\n" * 1000 + "END\n"
    module = parse_text(text, "DEEP.src")
    nodes = list(ast.walk(module))
    assert sum(isinstance(n, ast.If) for n in nodes) == 1000
    ifs = [n for n in nodes if isinstance(n, ast.If)]
    assert [n.line for n in ifs] == sorted(n.line for n in ifs)  # outermost first
    assert isinstance(nodes[-1], ast.IntLiteral)  # the assignment's value, innermost and last


# ---------------------------------------------------------------- constructs of KSS 8 and of
# real controller files that the parser did not read before (issue 15)


@pytest.mark.parametrize(
    "head", ["DEFFCT CHAR[128] NAME(A:IN)", "GLOBAL DEFFCT CHAR [32] NAME(A:IN)"]
)
def test_a_function_may_return_an_array(head):
    (fct,) = parse_text(f"{head}\nINT A\nDECL CHAR R[128]\nRETURN R[]\nENDFCT\n", "t.src").routines
    assert (fct.name, fct.return_type) == ("NAME", "CHAR")
    assert isinstance(fct.return_size, ast.IntLiteral) and fct.return_size.value in (128, 32)


def test_a_scalar_function_has_no_return_size():
    (fct,) = parse_text("DEFFCT INT F()\nRETURN 1\nENDFCT\n", "t.src").routines
    assert fct.return_size is None


def test_array_parameters_of_several_dimensions():
    text = "DEF MAT(A[,]:OUT, X[]:OUT, B[,,]:IN, N:IN)\nREAL A[,], X[], B[,,]\nINT N\nEND\n"
    (mat,) = parse_text(text, "t.src").routines
    assert [(p.name, p.is_array, p.mode) for p in mat.params] == [
        ("A", True, "OUT"),
        ("X", True, "OUT"),
        ("B", True, "IN"),
        ("N", False, "IN"),
    ]


@pytest.mark.parametrize("text", ["#STATE", "# State", "#\tSTATE"])
def test_an_enum_literal_may_have_a_space_after_the_hash(text):
    literal = expr(text)
    assert isinstance(literal, ast.EnumLiteral) and literal.name.upper() == "STATE"


def test_on_error_proceed_is_a_statement():
    first, second = statements("ON_ERROR_PROCEED\nX=1")
    assert isinstance(first, ast.OnErrorProceed) and isinstance(second, ast.Assign)


def test_spline_blocks_with_their_segments():
    spline, ptp_spline = statements(
        "SPLINE WITH $ACC=0.5\n  SPL P1\n  SLIN P2 WITH $VEL.CP=0.2\n  SCIRC P3, P4, CA 90\n"
        "  TRIGGER WHEN PATH=-20 DELAY=0 DO $OUT[3]=TRUE\nENDSPLINE\n"
        "PTP_SPLINE\n  SPTP P5\nENDSPLINE C_SPL"
    )
    assert isinstance(spline, ast.SplineBlock) and spline.kind == "SPLINE"
    assert [type(s).__name__ for s in spline.body] == ["Motion", "Motion", "Motion", "Trigger"]
    assert [s.kind for s in spline.body[:3]] == ["SPL", "SLIN", "SCIRC"]
    assert len(spline.with_assignments) == 1
    assert ptp_spline.kind == "PTP_SPLINE" and ptp_spline.approximation == ("C_SPL",)
    assert [s.kind for s in ptp_spline.body] == ["SPTP"]
