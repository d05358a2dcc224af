"""The KR C1 audit: every statement, type, system variable and declaration the skill's templates
emit, with the evidence that the KR C1's system software has it.

One table for three readers: docs/krc1-audit.md is rendered from it (`audit_markdown`, a test
keeps the page in step), `krlgen check --profile krc1` reports each construct whose evidence is
for later system software only (`UNVERIFIED_ON_KRC1`), and the templates avoid a construct
where a form exists on every generation (a subprogram with an OUT parameter instead of a function
returning E6POS). Source tags resolve in docs/sources.md ("Controller facts and their tags"):
[P] is the paper, whose skill ran on a KR C1; [S24] a secondary page citing KUKA's KRL
reference of Release 4.1, the release that covered the KR C1 and the KR C2 [S22].
"""

from __future__ import annotations

from dataclasses import dataclass

# How sure krlgen is that the KR C1 has a construct.
KRC1 = "KR C1"  # evidence from the KR C1's own generation: the paper, Release 4.1
CORE = "core"  # later evidence only, but KRL's core language: taken as present [I]
LATER = "later only"  # later evidence only: `krlgen check --profile krc1` reports it


@dataclass(frozen=True)
class Audited:
    """One construct of the generated program and why krlgen believes the KR C1 has it."""

    construct: str  # as a KRL reader writes it
    kind: str  # statement, declaration, type, system variable, function
    used_for: str  # what the skill uses it for
    evidence: str  # the sources, with their tags
    status: str  # KRC1, CORE or LATER
    keys: tuple[str, ...] = ()  # what `krlgen check` looks for (verifier.krl.audit)


AUDIT = (
    Audited(
        "DEF name(V_S:IN, V_F:IN) ... END",
        "statement",
        "the skill: a subprogram with two IN parameters",
        "[P]: the skill's interface on the KR C1 is a global subprogram with two IN parameters",
        KRC1,
    ),
    Audited(
        "DEFDAT name PUBLIC ... ENDDAT, DECL with initial values",
        "declaration",
        "the cell's constants and the result in the module's data list",
        "[P]: everything but the two velocities lives in the module's data list",
        KRC1,
    ),
    Audited(
        "INTERRUPT DECL n WHEN cond DO handler(), INTERRUPT ON n, INTERRUPT OFF n",
        "statement",
        "the barriers' edges and the too-large guard",
        "[P]: both barriers on interrupt-capable inputs, their detection specified for the KR C1",
        KRC1,
    ),
    Audited(
        "LIN to an E6POS variable, $VEL.CP",
        "statement",
        "every motion of the skill, at the path velocities V_S, V_F",
        "[P]: straight scans and feeds at a path velocity; E6POS is in its own row",
        KRC1,
    ),
    Audited(
        "BRAKE, RESUME, $ADVANCE=0",
        "statement",
        "stop the watched motion and leave it from the edge handler",
        "[S24]: RESUME needs $ADVANCE=0 (KRL reference, Release 4.1); [P]: the robot stops "
        "after the second switch; [S5] the same pattern in KSS 8's brake test",
        KRC1,
    ),
    Audited(
        "$POS_INT",
        "system variable",
        "where the robot was when a barrier switched",
        "[P]: the position at each switch is recorded without stopping; the variable's name "
        "[M], [S16]",
        KRC1,
    ),
    Audited(
        "IF, LOOP/EXIT, RETURN, WAIT FOR, WAIT SEC, SQRT, AND/OR/NOT",
        "statement",
        "the skill's control flow and the travel between two edges",
        "[S2] every generation's grammar; [M]",
        CORE,
    ),
    Audited(
        "parameters :OUT",
        "declaration",
        "results of the subprograms (RES, OFFSET_POINT's point)",
        "[S2], [S5]; [M]",
        CORE,
    ),
    Audited(
        "DEFFCT INT ... ENDFCT, RETURN(value)",
        "statement",
        "EDGE_RESULT: what a barrier's two edges say",
        "[S2], [S4]; [M]",
        CORE,
    ),
    Audited(
        "DEFFCT returning a structure (E6POS)",
        "statement",
        "not emitted: OFFSET_POINT is a subprogram with an OUT parameter",
        "[S2] only (KSS 8 grammar)",
        LATER,
        keys=("deffct-structure",),
    ),
    Audited(
        "INT, REAL, BOOL, FRAME, CHAR arrays",
        "type",
        "values, the cell's frames, message texts",
        "[S2], [S3]; [M]",
        CORE,
    ),
    Audited(
        "E6POS",
        "type",
        "the skill's points (P_START, P_BEGIN, ...), from $POS_ACT and $POS_INT",
        "[S3] (KSS 8's $OPERATE); POS without external axes is the older type [M]",
        LATER,
        keys=("type:E6POS",),
    ),
    Audited(
        "CP, ORI_TYPE",
        "type",
        "saving and restoring the caller's $VEL, $ACC and $ORI_TYPE",
        "[S3]; [M]",
        LATER,
        keys=("type:CP", "type:ORI_TYPE"),
    ),
    Audited(
        "$ORI_TYPE=#VAR",
        "system variable",
        "the orientation's guidance on the skill's LINs",
        "[S3], [S4]; [M]",
        LATER,
        keys=("$ORI_TYPE",),
    ),
    Audited(
        "PTP $AXIS_ACT",
        "statement",
        "one motion in the skill's frames before P_START=$POS_ACT, so that $POS_ACT is in them "
        "whichever frames it is read in",
        "[S3] ($AXIS_ACT an E6AXIS in KSS 8's $OPERATE); on the KR C1 [M]",
        LATER,
        keys=("$AXIS_ACT",),
    ),
    Audited(
        "$BASE, $TOOL, $ACC.CP, $VEL.ORI1/2, $POS_ACT",
        "system variable",
        "the skill's frames and motion settings, the start pose",
        "[S3], [S4]; [M]: KRL's motion variables on every generation",
        CORE,
    ),
    Audited(
        "$TIMER[n], $TIMER_STOP[n], $TIMER_FLAG[n]",
        "system variable",
        "the too-large guard's countdown and the gripper's feedback wait, on one timer",
        "[S3], [S4]; the KR C1 has 16 or 32 timers [M uncertain]: the skill uses "
        "skill.guard_timer (default 1), which the cell check keeps within 16",
        CORE,
    ),
    Audited(
        "$IN, $OUT",
        "system variable",
        "the barriers, the valves and the gripper's switches",
        "[P]: digital inputs and outputs; [S3]",
        KRC1,
    ),
    Audited(
        "SIGNAL name $IN[n] in a module data list",
        "declaration",
        "names for the barriers', valves' and switches' inputs and outputs",
        "[S6] (KSS 8's $MACHINE.DAT: SIGNAL in a system data list); in a module's own data "
        "list [M]",
        LATER,
        keys=("signal-in-datalist",),
    ),
    Audited(
        "CONTINUE",
        "statement",
        "in the edge handlers: reading $POS_INT must not stop the advance run",
        "[S10] (KSS 8 training)",
        LATER,
        keys=("CONTINUE",),
    ),
    Audited(
        "BRAKE F",
        "statement",
        "the feed's stop and the too-large guard: stop as fast as possible",
        "[S16] (KR C4, mxAutomation); [M]",
        LATER,
        keys=("BRAKE F",),
    ),
    Audited(
        "$MSG_T",
        "system variable",
        "the operator's message when the skill gives up (krc1, krc2)",
        "[M]: the message structure of KSS 2.x to 4.x; member names and lengths as recalled",
        LATER,
        keys=("$MSG_T",),
    ),
    Audited(
        "SET_KRLMSG, KRLMSG_T, KRLMSGPAR_T, KRLMSGOPT_T, FOR",
        "function",
        "the operator's message on KSS 8 (profile krc4 only)",
        "[S3]: KSS 8's $OPERATE; not emitted for the KR C1",
        LATER,
    ),
)

# What `krlgen check --profile krc1` reports as not verified for the KR C1: key -> the row.
UNVERIFIED_ON_KRC1 = {key: a for a in AUDIT if a.status == LATER for key in a.keys}


def audit_markdown() -> str:
    """The audit as the table of docs/krc1-audit.md."""
    rows = [
        "| construct | kind | the skill uses it for | evidence | KR C1 |",
        "|---|---|---|---|---|",
    ]
    for a in AUDIT:
        rows.append(f"| `{a.construct}` | {a.kind} | {a.used_for} | {a.evidence} | {a.status} |")
    return "\n".join(rows) + "\n"
