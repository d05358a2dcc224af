"""The system variables, system routines and standard globals a KSS profile knows.

One table for the static checks (is the name declared? may a program write it? does this
controller have it?) and, later, for the interpreter's initial state. Types are KRL type names;
`dims` gives array sizes per profile. Names come from the KSS 8 system files in the KRL
reference (sections 3.4, 5, 8, 9); KR C1 availability is assumed where no source says otherwise
(see the README's model assumptions): the core motion, I/O, timer and interrupt variables exist
on every profile, and what the reference lists as added later is marked with the profile it needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PROFILES = ("krc1", "krc2", "krc4")


@dataclass(frozen=True)
class SystemVar:
    """A system variable: its type, whether programs may write it, from which profile it exists."""

    name: str
    type: str
    read_only: bool = False
    since: str = "krc1"
    dims: dict[str, tuple[int, ...]] = field(default_factory=dict)

    def exists_on(self, profile: str) -> bool:
        return PROFILES.index(profile) >= PROFILES.index(self.since)


def _io(n1: int, n2: int, n4: int) -> dict[str, tuple[int, ...]]:
    return {"krc1": (n1,), "krc2": (n2,), "krc4": (n4,)}


_VARS = [
    # I/O (krl-reference 9); counts per profile are model assumptions for the KR C1.
    SystemVar("$IN", "BOOL", read_only=True, dims=_io(1026, 4096, 8192)),
    SystemVar("$OUT", "BOOL", dims=_io(1024, 4096, 8192)),
    SystemVar("$ANIN", "REAL", read_only=True, dims=_io(32, 32, 32)),
    SystemVar("$ANOUT", "REAL", dims=_io(32, 32, 32)),
    SystemVar("$OUT_C", "BOOL", since="krc4", dims=_io(0, 0, 8192)),
    # Timers and flags (krl-reference 8).
    SystemVar("$TIMER", "INT", dims=_io(16, 32, 64)),
    SystemVar("$TIMER_STOP", "BOOL", dims=_io(16, 32, 64)),
    SystemVar("$TIMER_FLAG", "BOOL", read_only=True, dims=_io(16, 32, 64)),
    SystemVar("$FLAG", "BOOL", dims=_io(999, 999, 1024)),
    SystemVar("$CYCFLAG", "BOOL", dims=_io(32, 32, 256)),
    # Motion parameters (krl-reference 5.2).
    SystemVar("$VEL", "CP"),
    SystemVar("$ACC", "CP"),
    SystemVar("$APO", "CONT"),
    SystemVar("$VEL_AXIS", "REAL", dims=_io(6, 6, 6)),
    SystemVar("$ACC_AXIS", "REAL", dims=_io(6, 6, 6)),
    SystemVar("$VEL_EXTAX", "REAL", dims=_io(6, 6, 6)),
    SystemVar("$ACC_EXTAX", "REAL", dims=_io(6, 6, 6)),
    SystemVar("$ORI_TYPE", "ORI_TYPE"),
    SystemVar("$CIRC_TYPE", "CIRC_TYPE"),
    SystemVar("$OV_PRO", "INT"),
    SystemVar("$ADVANCE", "INT"),
    SystemVar("$ACT_ADVANCE", "INT", read_only=True),
    # Frames (krl-reference 5.3).
    SystemVar("$WORLD", "FRAME", read_only=True),
    SystemVar("$ROBROOT", "FRAME", read_only=True),
    SystemVar("$NULLFRAME", "FRAME", read_only=True),
    SystemVar("$BASE", "FRAME"),
    SystemVar("$TOOL", "FRAME"),
    SystemVar("$IPO_MODE", "IPO_MODE"),
    SystemVar("$ACT_BASE", "INT"),
    SystemVar("$ACT_TOOL", "INT"),
    # Main-run copies (krl-reference 5.3): the controller writes them.
    *(
        SystemVar(f"${name}_C", type_, read_only=True)
        for name, type_ in (
            ("VEL", "CP"),
            ("ACC", "CP"),
            ("APO", "CONT"),
            ("BASE", "FRAME"),
            ("TOOL", "FRAME"),
            ("ORI_TYPE", "ORI_TYPE"),
            ("CIRC_TYPE", "CIRC_TYPE"),
            ("IPO_MODE", "IPO_MODE"),
        )
    ),
    # Positions (krl-reference 5.4): written by the controller only.
    *(
        SystemVar(f"$POS_{s}", "E6POS", read_only=True)
        for s in ("ACT", "INT", "RET", "BACK", "FOR")
    ),
    *(
        SystemVar(f"$AXIS_{s}", "E6AXIS", read_only=True)
        for s in ("ACT", "INT", "RET", "BACK", "FOR")
    ),
    SystemVar("$POS_ACT_MES", "E6POS", read_only=True, since="krc4"),
    SystemVar("$AXIS_ACT_MEAS", "E6AXIS", read_only=True, since="krc4"),
    SystemVar("$VEL_ACT", "REAL", read_only=True),
    SystemVar("$NEARPATHTOL", "REAL"),
    SystemVar("$SOFTN_END", "REAL", dims=_io(12, 12, 12)),
    SystemVar("$SOFTP_END", "REAL", dims=_io(12, 12, 12)),
    SystemVar("$DISTANCE", "REAL", read_only=True, since="krc4"),
    # Program and system state.
    SystemVar("$STOPMESS", "BOOL", read_only=True),
    SystemVar("$POWER_FAIL", "BOOL", read_only=True),
    SystemVar("$MODE_OP", "MODE_OP", read_only=True),
    SystemVar("$PRO_IP", "PRO_IP", read_only=True),
    SystemVar("$DATE", "DATE", read_only=True),
    SystemVar("$ERR", "ERROR_T", read_only=True, since="krc4"),
    SystemVar("$BWDSTART", "BOOL", since="krc2"),
]

SYSTEM_VARS: dict[str, SystemVar] = {v.name: v for v in _VARS}

# Structure and enum types every profile has built in or declares in $OPERATE (krl-reference 3.4).
SYSTEM_TYPES = frozenset(
    [
        "INT",
        "REAL",
        "BOOL",
        "CHAR",
        "AXIS",
        "E6AXIS",
        "E3AXIS",
        "FRAME",
        "POS",
        "E6POS",
        "E3POS",
        "LOAD",
        "INERTIA",
        "CP",
        "CONT",
        "DATE",
        "STOPMESS",
        "STATE_T",
        "PRO_IP",
        "INT_INFO",
        "ORI_TYPE",
        "CIRC_TYPE",
        "IPO_MODE",
        "MODE_OP",
        "MODUS_T",
        "CMD_STAT",
        "SW_ONOFF",
    ]
)

# Routines the standard environment provides (BAS and its interrupt handler from R1/System, the
# math functions of every profile, string and message functions from KSS 8 on).
SYSTEM_ROUTINES: dict[str, str] = {
    **{name: "krc1" for name in ("BAS", "IR_STOPM", "P00")},
    **{name: "krc1" for name in ("ABS", "SQRT", "SIN", "COS", "TAN", "ACOS", "ATAN2")},
    **{name: "krc1" for name in ("COPEN", "CREAD", "CWRITE", "CCLOSE", "SREAD", "SWRITE")},
    **{
        name: "krc4"
        for name in (
            "STRLEN",
            "STRADD",
            "STRCOMP",
            "STRCOPY",
            "STRFIND",
            "STRCLEAR",
            "STRDECLLEN",
            "STRTOINT",
            "STRTOREAL",
            "STRTOBOOL",
            "VARSTATE",
            "VARTYPE",
            "INV_POS",
            "FORWARD",
            "INVERSE",
            "TIMER_LIMIT",
            "FRAND",
            "SET_KRLMSG",
            "CLEAR_KRLMSG",
            "EXISTS_KRLMSG",
            "MSGNOTIFY",
            "MSGQUIT",
            "MSGDIALOG",
            "MSGSTATE",
            "MSGLOOP",
            "SET_KRLDLG",
            "EXISTS_KRLDLG",
        )
    },
}

# Globals of R1/System/$CONFIG.DAT in a standard installation, known even when the checked tree
# does not contain that file.
STANDARD_GLOBALS = frozenset(
    """HOME XHOME BASE_DATA TOOL_DATA LOAD_DATA PDAT_ACT LDAT_ACT FDAT_ACT DEF_FLAG_TYPE
    DEF_ADVANCE DEF_VEL_CP DEF_ACC_CP DEF_VEL_PTP DEF_ACC_PTP DEF_OV_PRO PDEFAULT LDEFAULT
    FDEFAULT""".split()  # noqa: SIM905 - a word list reads better as text
)


def system_var(name: str) -> SystemVar | None:
    """The system variable called `name` (any case), or None."""
    return SYSTEM_VARS.get(name.upper())
