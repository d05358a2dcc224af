"""Where KRL values live: variables (cells), elements, members, signals; and the tree's modules.

An lvalue resolves to a reference with `get()` and `set(value)` and a `type`, so reading,
assigning and passing `:OUT` parameters all go through one path. `Program` loads a parsed tree:
each module's data list becomes cells, PUBLIC `GLOBAL`s and `$CONFIG`-style lists become globals,
`SIGNAL`s become aliases of `$IN`/`$OUT`, `IMPORT`s aliases of another module's cell.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

from verifier.controller.operators import constant_value
from verifier.controller.values import (
    UNSET,
    Aggregate,
    KrlRuntimeError,
    KrlType,
    TypeTable,
    convert,
    default_value,
    merge_struct,
    predefined_types,
    string_value,
)
from verifier.krl import ast
from verifier.krl.program_tree import ProgramTree


class Cell:
    """One variable: its type and value."""

    __slots__ = ("name", "type", "value")

    def __init__(self, name: str, t: KrlType, value=UNSET):
        self.name = name
        self.type = t
        self.value = value


def store(current, value, t: KrlType, types: TypeTable, what: str):
    """The new content of a storage place of type `t` after assigning `value` to it."""
    if t.dims:
        if isinstance(value, str):  # CHAR array = "text"
            if t.name != "CHAR":
                raise KrlRuntimeError(f"{what}: a string cannot be assigned to a {t.name} array")
            return string_value(value, t.dims[0])
        if isinstance(value, list):
            return copy.deepcopy(value)
        raise KrlRuntimeError(f"{what}: only a whole array or a string can be assigned to an array")
    if types.is_struct(t.name) and isinstance(value, dict):
        if isinstance(value, Aggregate) and isinstance(current, dict):
            return merge_struct(current, value, t, types, what)
        return merge_struct({}, value, t, types, what, whole=True)
    return convert(value, t, types, what)


class Ref:
    """A place a value can be read from and stored into."""

    type: KrlType

    def get(self):
        raise KrlRuntimeError("cannot be read")

    def set(self, value) -> None:
        raise KrlRuntimeError("cannot be written")


class CellRef(Ref):
    __slots__ = ("cell", "type", "types")

    def __init__(self, cell: Cell, types: TypeTable):
        self.cell = cell
        self.types = types
        self.type = cell.type

    def get(self):
        value = self.cell.value
        if value is UNSET:
            raise KrlRuntimeError(f"{self.cell.name} value invalid", 1422)
        return value

    def set(self, value) -> None:
        self.cell.value = store(self.cell.value, value, self.type, self.types, self.cell.name)


class ItemRef(Ref):
    """An array element or a structure member: `container[key]`."""

    __slots__ = ("container", "key", "type", "types", "what")

    def __init__(self, container, key, t: KrlType, types: TypeTable, what: str):
        self.container = container
        self.key = key
        self.type = t
        self.types = types
        self.what = what

    def get(self):
        value = self.container[self.key]
        if value is UNSET:
            raise KrlRuntimeError(f"{self.what} value invalid", 1422)
        return value

    def set(self, value) -> None:
        self.container[self.key] = store(
            self.container[self.key], value, self.type, self.types, self.what
        )


class ReadOnly(Ref):
    """A read-only view: what the controller writes ($POS_ACT, $AXIS_INT ...) and its parts."""

    def __init__(self, inner: Ref, what: str):
        self.inner = inner
        self.type = inner.type
        self.what = what
        self.read_only = True

    def get(self):
        return self.inner.get()

    def set(self, value) -> None:
        raise KrlRuntimeError(f"{self.what} is write-protected", 1421)


def _keep_read_only(base: Ref, ref: Ref, what: str) -> Ref:
    return ReadOnly(ref, what) if getattr(base, "read_only", False) else ref


def element(ref: Ref, indices: list[int], types: TypeTable, what: str) -> Ref:
    """The element `indices` (1-based) of the array behind `ref`."""
    t = ref.type
    if not t.dims:
        raise KrlRuntimeError(f"{what} is no array")
    if len(indices) != len(t.dims):
        raise KrlRuntimeError(f"{what} has {len(t.dims)} dimensions, {len(indices)} indices given")
    container = ref.cell.value if isinstance(ref, CellRef) else ref.get()
    for n, (i, size) in enumerate(zip(indices, t.dims)):
        if not 1 <= i <= size:
            raise KrlRuntimeError(f"Array index inadmissible: {what}[{i}] (1..{size})", 1409)
        if n < len(indices) - 1:
            container = container[i - 1]
    label = f"{what}[{','.join(map(str, indices))}]"
    return _keep_read_only(ref, ItemRef(container, indices[-1] - 1, t.element, types, label), what)


def member(ref: Ref, name: str, types: TypeTable, what: str) -> Ref:
    """The component `name` of the structure behind `ref`."""
    t = ref.type
    mt = types.member_type(t.name, name) if not t.dims else None
    if mt is None:
        raise KrlRuntimeError(f"{what} has no component {name}")
    container = ref.cell.value if isinstance(ref, CellRef) else ref.get()
    if container is UNSET:
        raise KrlRuntimeError(f"{what} value invalid", 1422)
    return _keep_read_only(ref, ItemRef(container, name, mt, types, f"{what}.{name}"), what)


@dataclass
class Signal:
    """`SIGNAL NAME $IN[a] [TO $IN[b]]`: one bit (BOOL) or a group of bits (INT, LSB first)."""

    name: str
    array: str  # $IN or $OUT
    first: int
    last: int


@dataclass
class Import:
    """`IMPORT TYPE NAME IS /R1/MODULE..VAR`: an alias of another module's data-list variable."""

    name: str
    module: str
    variable: str


@dataclass
class ModuleData:
    """A module at run time: its routines, data-list cells, signals and imports."""

    name: str
    file: str
    data_file: str = ""
    routines: dict[str, ast.Routine] = field(default_factory=dict)
    cells: dict[str, Cell] = field(default_factory=dict)
    signals: dict[str, Signal] = field(default_factory=dict)
    imports: dict[str, Import] = field(default_factory=dict)
    externals: dict[str, ast.ExtDecl] = field(default_factory=dict)
    initial: dict[str, object] = field(default_factory=dict)


def type_of_decl(type_name: str, dims) -> KrlType:
    sizes = tuple(constant_value(d) for d in dims) if dims else ()
    return KrlType(type_name.upper(), sizes)


class Program:
    """A loaded tree: types, modules, globals, the data lists' initial values (constant
    expressions, evaluated by verifier.controller.operators before any program runs)."""

    def __init__(self, tree: ProgramTree):
        self.types = predefined_types()
        self.modules: dict[str, ModuleData] = {}
        self.globals: dict[str, Cell] = {}
        self.global_signals: dict[str, Signal] = {}
        self._collect_types(tree)
        for entry in tree.modules:
            module = ModuleData(
                entry.name.upper(),
                entry.code.file if entry.code else "",
                entry.data.file if entry.data else "",
            )
            for routine in entry.routines:
                module.routines.setdefault(routine.name.upper(), routine)
            self.modules.setdefault(module.name, module)
            dat = entry.datalist
            if dat is not None:
                self._load_datalist(module, dat)

    def _collect_types(self, tree: ProgramTree) -> None:
        for entry in tree.modules:
            for m in (entry.code, entry.data):
                if m is None:
                    continue
                decls = list(m.datalist.items) if m.datalist else []
                for routine in m.routines:
                    decls += routine.declarations
                for decl in decls:
                    if isinstance(decl, ast.EnumDecl):
                        self.types.enums[decl.name.upper()] = [v.upper() for v in decl.values]
                    elif isinstance(decl, ast.StrucDecl):
                        self.types.structs[decl.name.upper()] = [
                            (
                                mem.name.upper(),
                                KrlType(
                                    mem.type_name.upper(),
                                    tuple(
                                        d.value
                                        for d in mem.dims or ()
                                        if isinstance(d, ast.IntLiteral)
                                    ),
                                ),
                            )
                            for mem in decl.members
                        ]

    def _load_datalist(self, module: ModuleData, dat: ast.DataList) -> None:
        system_list = dat.name.startswith("$")
        for decl in dat.items:
            try:
                self._load_declaration(module, decl, system_list)
            except KrlRuntimeError as exc:
                # Every finding of a data list is placed at its declaration, so the user sees
                # the .dat's line, not the .src that happens to be started.
                raise exc.at(module.data_file, decl.line, decl.column) from None

    def _load_declaration(self, module: ModuleData, decl, system_list: bool) -> None:
        if isinstance(decl, ast.VarDecl):
            for item in decl.items:
                t = type_of_decl(decl.type_name, item.dims)
                cell = Cell(item.name.upper(), t, default_value(t, self.types))
                if item.init is not None:
                    try:
                        cell.value = store(
                            cell.value, constant_value(item.init), t, self.types, item.name
                        )
                    except KrlRuntimeError as exc:
                        raise exc.at(module.data_file, item.line, item.column) from None
                module.cells[cell.name] = cell
                module.initial[cell.name] = copy.deepcopy(cell.value)
                if system_list or decl.is_global:
                    self.globals.setdefault(cell.name, cell)
        elif isinstance(decl, ast.SignalDecl):
            signal = self._signal(decl)
            module.signals[decl.name.upper()] = signal
            if system_list or decl.is_global:
                self.global_signals.setdefault(signal.name, signal)
        elif isinstance(decl, ast.ImportDecl):
            target = decl.path.strip().lstrip("/").split("/")[-1]
            mod_name, _, var = target.partition("..")
            module.imports[decl.name.upper()] = Import(
                decl.name.upper(), mod_name.upper(), var.upper()
            )
        elif isinstance(decl, ast.ExtDecl):
            module.externals[decl.name.upper()] = decl
        elif isinstance(decl, ast.DataInit):
            self._data_init(module, decl)

    def _signal(self, decl: ast.SignalDecl) -> Signal:
        def io(expr) -> tuple[str, int]:
            if isinstance(expr, ast.Index) and isinstance(expr.value, ast.Name) and expr.indices:
                return expr.value.name.upper(), constant_value(expr.indices[0])
            raise KrlRuntimeError(f"SIGNAL {decl.name}: only $IN[n] and $OUT[n] are modelled")

        array, first = io(decl.start)
        last = io(decl.end)[1] if decl.end is not None else first
        if array not in ("$IN", "$OUT"):
            raise KrlRuntimeError(f"SIGNAL {decl.name}: {array} is not modelled, only $IN and $OUT")
        return Signal(decl.name.upper(), array, first, last)

    def _data_init(self, module: ModuleData, decl: ast.DataInit) -> None:
        target = decl.target
        name = target
        while isinstance(name, (ast.Index, ast.Member)):
            name = name.value
        if not isinstance(name, ast.Name) or name.name.upper() not in module.cells:
            raise KrlRuntimeError("data-list initialisation of an undeclared name")
        cell = module.cells[name.name.upper()]
        ref: Ref = CellRef(cell, self.types)
        if isinstance(target, ast.Index):
            if all(i is None for i in target.indices):
                pass
            else:
                ref = element(
                    ref, [constant_value(i) for i in target.indices], self.types, cell.name
                )
        ref.set(constant_value(decl.value))
        module.initial[cell.name] = copy.deepcopy(cell.value)
