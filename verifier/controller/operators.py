"""KRL's operators and built-in functions on runtime values, and the value of a constant
expression (a data list's initial values, array sizes, I/O numbers).

Pure functions of values: the interpreter evaluates the operands in its frames and applies these;
the data lists are evaluated with the same functions before any program runs, without one.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from verifier.controller.values import (
    Aggregate,
    EnumValue,
    KrlRuntimeError,
    frame_of,
    frame_value,
    string_of,
    type_name_of,
    wrap_int,
)
from verifier.krl import ast


def _math(f, x, message: str):
    try:
        return f(x)
    except ValueError:
        raise KrlRuntimeError(message) from None


BUILTIN_FUNCTIONS: dict[str, Callable] = {
    "ABS": abs,
    "SQRT": lambda x: _math(math.sqrt, x, "SQRT of a negative number"),
    "SIN": lambda x: math.sin(math.radians(x)),
    "COS": lambda x: math.cos(math.radians(x)),
    "TAN": lambda x: math.tan(math.radians(x)),
    "ACOS": lambda x: math.degrees(_math(math.acos, x, "ACOS outside -1..1")),
    # ATAN2(Y, X) like C; KUKA's order is not certain (docs/model-assumptions.md).
    "ATAN2": lambda y, x: math.degrees(math.atan2(y, x)),
}

ARITHMETIC = {"+", "-", "*", "/"}
RELATIONAL = {"==", "<>", "<", "<=", ">", ">="}


def unary(op: str, value):
    """`op value` for NOT, B_NOT, - and +."""
    if op == "NOT":
        if not isinstance(value, bool):
            raise KrlRuntimeError(f"NOT needs a BOOL, not {type_name_of(value)}")
        return not value
    if op == "B_NOT":
        return wrap_int(~value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise KrlRuntimeError(f"'{op}' needs a number, not {type_name_of(value)}")
    return -value if op == "-" else value


def binary(op: str, left, right):
    """`left op right`; both operands are evaluated first, as KRL does (no short circuit)."""
    if op in ARITHMETIC:
        if not (is_number(left) and is_number(right)):
            raise KrlRuntimeError(
                f"'{op}' needs numbers, not {type_name_of(left)} and {type_name_of(right)}"
            )
        if op == "+":
            return left + right
        if op == "-":
            return left - right
        if op == "*":
            return left * right
        if right == 0:
            raise KrlRuntimeError("Division by 0", 1441)
        if isinstance(left, int) and isinstance(right, int):
            quotient = abs(left) // abs(right)
            return quotient if (left >= 0) == (right >= 0) else -quotient
        return left / right
    if op in RELATIONAL:
        return compare(op, left, right)
    if op in ("AND", "OR", "EXOR"):
        if not (isinstance(left, bool) and isinstance(right, bool)):
            raise KrlRuntimeError(
                f"{op} needs BOOL operands, not {type_name_of(left)} and "
                f"{type_name_of(right)} (comparisons bind weaker than {op})"
            )
        return (left and right) if op == "AND" else (left or right) if op == "OR" else left != right
    if op in ("B_AND", "B_OR", "B_EXOR"):
        if not (isinstance(left, int) and isinstance(right, int)):
            raise KrlRuntimeError(f"{op} needs INT operands")
        return left & right if op == "B_AND" else left | right if op == "B_OR" else left ^ right
    if op == ":":
        return geometric(left, right)
    raise KrlRuntimeError(f"operator {op} is not modelled")


def geometric(left, right):
    """`left:right`: frames chained; the result keeps the right operand's other components."""
    if not (isinstance(left, dict) and isinstance(right, dict)):
        raise KrlRuntimeError("':' needs two frames or positions")
    return frame_value(frame_of(left) * frame_of(right), right)  # a plain dict: whole


def is_number(value) -> bool:
    """INT or REAL (a BOOL is no number in KRL)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def compare(op: str, left, right) -> bool:
    """`left op right` for the relational operators, on numbers, BOOLs, enum values, strings."""
    if is_number(left) and is_number(right):
        pass
    elif (
        isinstance(left, bool)
        and isinstance(right, bool)
        or (isinstance(left, EnumValue) and isinstance(right, EnumValue))
    ):
        if op not in ("==", "<>"):
            raise KrlRuntimeError(f"'{op}' cannot compare {type_name_of(left)} values")
        left, right = (left.name, right.name) if isinstance(left, EnumValue) else (left, right)
    elif isinstance(left, list) and isinstance(right, (str, list)) or isinstance(left, str):
        left = string_of(left) if isinstance(left, list) else left
        right = string_of(right) if isinstance(right, list) else right
    else:
        raise KrlRuntimeError(
            f"'{op}' cannot compare {type_name_of(left)} with {type_name_of(right)}"
        )
    if op == "==":
        return left == right
    if op == "<>":
        return left != right
    if op == "<":
        return left < right
    if op == "<=":
        return left <= right
    if op == ">":
        return left > right
    return left >= right


def constant_value(expr: ast.Expr):
    """The value of a constant expression: literals, enum values, aggregates of constants, and
    operators on them. A name or a call is no constant (the data list is loaded before any
    program runs, so there is nothing it could read)."""
    kind = type(expr)
    if kind in (ast.IntLiteral, ast.RealLiteral, ast.BoolLiteral, ast.StringLiteral):
        return expr.value
    if kind is ast.EnumLiteral:
        return EnumValue(expr.name.upper())
    if kind is ast.Aggregate:
        return Aggregate((item.name.upper(), constant_value(item.value)) for item in expr.items)
    if kind is ast.UnaryOp:
        return unary(expr.op, constant_value(expr.operand))
    if kind is ast.BinaryOp:
        return binary(expr.op, constant_value(expr.left), constant_value(expr.right))
    for node in ast.walk(expr):
        if isinstance(node, ast.Name):
            raise KrlRuntimeError(f"{node.name}: a data-list initial value must be a constant")
    if kind is ast.Call:
        raise KrlRuntimeError(f"{expr.name}(...): a data-list initial value must be a constant")
    raise KrlRuntimeError(f"{kind.__name__} is not a constant krlgen can evaluate")
