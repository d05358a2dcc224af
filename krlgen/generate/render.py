"""Rendering: a validated cell, through the Jinja templates, into the text of the KRL files.

All arithmetic on cell values happens here (the templates only place values), every value goes
through the `krl` filter and every free text through `krl_text`. The output is CR LF, 7-bit
ASCII, and the same bytes for the same cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from krlgen.model.cell import CONFIRM_RUN_MM, Cell
from krlgen.model.controllers import PROFILES
from krlgen.model.diagnostics import Finding, InputError
from krlgen.model.literals import krl, krl_text
from krlgen.model.robot import MODELS

if TYPE_CHECKING:
    import jinja2


@dataclass(frozen=True)
class Result:
    """One value of the skill's result variable. A result the skill gives up with has a `key`
    (the KR C1's $MSG_T.KEY, at most 24 characters) and a `text` (KSS 8's message, at most
    80): the operator's message."""

    name: str
    code: int
    meaning: str
    key: str | None = None
    text: str | None = None


RESULTS = (
    Result("RES_RUNNING", 0, "not finished: the skill is running or was stopped"),
    Result("RES_OK", 1, "picked up: the cable is between the jaws, B2 is interrupted"),
    Result(
        "RES_NOTHING",
        2,
        "nothing found: B1 saw nothing in any scan",
        "NOTHING_IN_RANGE",
        "Cable not found: B1 saw nothing in any scan",
    ),
    Result(
        "RES_TOO_LARGE",
        3,
        "object too large: no second edge within DS_MAX",
        "OBJECT_TOO_LARGE",
        "Object too large for the jaws: no second edge within DS_MAX",
    ),
    Result(
        "RES_GRASP_FAILED",
        4,
        "grasp failed: B2 not interrupted after closing, every try",
        "GRASP_FAILED",
        "Grasp failed in every try: B2 not interrupted after closing",
    ),
    Result(
        "RES_BLOCKED",
        5,
        "a barrier saw an object already when its step began",
        "BARRIER_BLOCKED",
        "A barrier saw an object already when its step began",
    ),
    Result(
        "RES_BAD_PARAM",
        6,
        "V_S not in 0 < v <= V_PATH_MAX, or V_F not in 0 < v <= V_FEED_MAX",
        "BAD_VELOCITY",
        "V_S or V_F out of range: nothing moved",
    ),
    Result(
        "RES_GRIPPER_FAULT",
        7,
        "the gripper's feedback input did not confirm the jaws",
        "GRIPPER_FAULT",
        "Gripper fault: the feedback switch did not confirm the jaws",
    ),
)

# A pulse of B1 shorter than this share of the cable's diameter is a flicker, not the cable.
FLICKER_SHARE = 0.25

# Half the KR C1's 14 ms interrupt detection uncertainty (the paper): the controller's mean delay.
DETECTION_DELAY_S = 0.007

# The files a build writes, relative to the output folder, and the template of each.
PROGRAM_DIR = "R1/Program"
TEMPLATES = {".src": "skill.src.j2", ".dat": "skill.dat.j2"}


def builtin_templates() -> Path:
    """The folder of the templates shipped with krlgen.

    An installed krlgen has them in the package (`krlgen/templates`); a source checkout, and an
    editable install of it, in the repository's top-level `templates/`.
    """
    package = Path(__file__).resolve().parent.parent  # krlgen/
    for candidate in (package / "templates", package.parent / "templates"):
        if (candidate / TEMPLATES[".src"]).is_file():
            return candidate
    raise FileNotFoundError(f"krlgen's templates are missing (looked in {package / 'templates'})")


def environment(site_templates: Path | None = None) -> jinja2.Environment:
    """The Jinja environment; templates in `site_templates` override the shipped ones by name.
    Jinja is imported here, where a rendering begins: `krlgen verify` of a built tree renders
    nothing and need not load it (about 25 ms of every run)."""
    import jinja2

    loaders: list[jinja2.BaseLoader] = [jinja2.FileSystemLoader(str(builtin_templates()))]
    if site_templates is not None:
        loaders.insert(0, jinja2.FileSystemLoader(str(site_templates)))
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader(loaders),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        newline_sequence="\r\n",
        autoescape=False,
    )
    env.filters["krl"] = krl
    env.filters["krl_text"] = krl_text
    return env


def skill_context(cell: Cell, cell_file: str) -> dict:
    """The values the skill templates place, computed from the cell."""
    skill, io, b1, b2 = cell.skill, cell.io, cell.barriers.b1, cell.barriers.b2
    eta, xi = cell.eta, cell.xi
    # +1 when eta is xi turned counter-clockwise (seen from above), -1 otherwise.
    side = 1.0 if xi[0] * eta[1] - xi[1] * eta[0] > 0 else -1.0
    alpha = math.radians(b1.alpha)
    # B1's line of sight: xi turned by alpha about the base's Z axis. The feed follows it.
    feed = (
        math.cos(alpha) * xi[0] - math.sin(alpha) * xi[1],
        math.sin(alpha) * xi[0] + math.cos(alpha) * xi[1],
    )
    # After the scan the TCP moves along eta until the gripper's axis, once turned by alpha, lies
    # on B1's line of sight: Delta_Gripper, less what B1 sitting off the TCP along xi adds at alpha.
    align_eta = b1.offset.eta - side * b1.offset.xi * math.tan(alpha)
    return {
        "module": skill.name,
        "comment": skill.comment,
        "cell_file": Path(cell_file).name,
        "cable_form": cell.cable.form,
        "results": RESULTS,
        "messages": PROFILES[cell.robot.kss_profile].messages,
        "io": {
            "b1_in": io.b1_in,
            "b2_in": io.b2_in,
            "b1_sees": io.b1_active == "high",
            "b2_sees": io.b2_active == "high",
            "open_out": io.gripper_open_out,
            "close_out": io.gripper_close_out,
            "opened_in": io.gripper_opened_in,
            "closed_in": io.gripper_closed_in,
        },
        "base": cell.robot.base.frame,
        "tool": cell.robot.tool.frame,
        "eta": eta,
        "xi": xi,
        "feed": feed,
        "alpha": b1.alpha,
        "delta_gripper": b1.offset.eta,
        "b1_behind": -b1.offset.xi,
        "align_eta": align_eta,
        "b2_to_tcp": b2.offset_xi,
        "grip_time": cell.gripper.closing_time,
        "grip_wait_ms": round(cell.feedback_wait * 1000),
        "aperture": cell.gripper.aperture,
        "scan_len": skill.max_scan_length,
        "d_max": cell.d_max,
        "ds_max": skill.delta_s_max,
        # B1's pulse on a round cable is at least about two thirds of its diameter (8.5 of 13 mm
        # on black tape at 80 mm, docs/experiments.md); a flicker lasts a cycle or two.
        "ds_flicker": cell.cable.diameter * FLICKER_SHARE,
        "cable_diameter": cell.cable.diameter,
        # $POS_INT is latched once per interpolation cycle, so a travel between two edges is
        # off by up to one cycle's travel either way (docs/cell-file.md, delta_s_max). The
        # confirming pass is slow enough that two of its steps fit into what the aperture
        # leaves beyond DS_MAX: what it accepts fits the jaws.
        "t_ipo": PROFILES[cell.robot.kss_profile].ipo_tick_s,
        "v_confirm": confirm_velocity(cell),
        "confirm_run": CONFIRM_RUN_MM,
        "end_run": cell.end_run,
        "feed_len": skill.max_feed_length,
        "rescans": skill.rescans,
        "retries": skill.retries,
        "retry_feed_scale": skill.retry_feed_scale,
        "v_move": skill.v_move,
        "v_path_max": MODELS[cell.robot.model].v_path_max,
        # The fastest feed that stops the cable short of the palm (Cell.v_feed_max).
        "v_feed_max": min(MODELS[cell.robot.model].v_path_max, cell.v_feed_max),
        "palm_distance": cell.palm_distance,
        "acc_path": skill.acc_path,
        "vel_ori": skill.vel_ori,
        "guard_timer": skill.guard_timer,
        "guard_margin_b1_ms": round(cell.guard_margin("B1") * 1000),
        "guard_margin_b2_ms": round(cell.guard_margin("B2") * 1000),
        "ir": skill.interrupts.model_dump(),
        # The nominal delay of an edge: the barrier's response time plus half the KR C1's 14 ms
        # interrupt detection uncertainty.
        "latency_compensation": skill.latency_compensation,
        "recheck_empty_scan": skill.recheck_empty_scan,
        "lat_b1": b1.response_time + DETECTION_DELAY_S,
        "lat_b2": b2.response_time + DETECTION_DELAY_S,
    }


def confirm_velocity(cell: Cell) -> float:
    """The too-large check's confirming pass (m/s): slow enough that the travel it measures,
    off by at most one interpolation cycle's travel, tells DS_MAX from the aperture."""
    tick = PROFILES[cell.robot.kss_profile].ipo_tick_s
    gap = cell.gripper.aperture - cell.skill.delta_s_max  # mm, > 0 (cell validation)
    return math.floor(gap / (2 * tick)) / 1000 if gap >= 2 * tick else gap / (2 * tick) / 1000


def render_skill(
    cell: Cell, cell_file: str, site_templates: Path | None = None
) -> dict[str, bytes]:
    """The files of the skill, as {path relative to the output folder: bytes}."""
    import jinja2

    env = environment(site_templates)
    context = skill_context(cell, cell_file)
    files = {}
    for suffix, template_name in TEMPLATES.items():
        path = f"{PROGRAM_DIR}/{cell.skill.name}{suffix}"
        try:
            text = env.get_template(template_name).render(context)
        except jinja2.TemplateSyntaxError as exc:
            raise InputError(
                [
                    Finding(
                        exc.filename or template_name,
                        exc.lineno or 1,
                        1,
                        f"template syntax: {exc.message}",
                    )
                ]
            ) from None
        except jinja2.TemplateNotFound as exc:
            raise InputError(
                [
                    Finding(
                        str(site_templates or "templates"), 1, 1, f"template {exc.name!r} not found"
                    )
                ]
            ) from None
        except UnicodeDecodeError as exc:
            raise InputError(
                [
                    Finding(
                        _template_path(site_templates, template_name),
                        1,
                        1,
                        f"is not a UTF-8 text file (byte {exc.start + 1}: {exc.reason}), "
                        "so it cannot be a template",
                    )
                ]
            ) from None
        except RecursionError:
            raise InputError(
                [
                    Finding(
                        _template_file(env, template_name),
                        1,
                        1,
                        "cannot render: a macro or include calls itself without end",
                    )
                ]
            ) from None
        except (jinja2.TemplateError, ArithmeticError, LookupError, TypeError, ValueError) as exc:
            # The template's own mistake ({{ 1/0 }}, a missing key), said at its line.
            detail = str(exc) or type(exc).__name__
            if isinstance(exc, ArithmeticError):
                detail += f" ({type(exc).__name__})"
            raise InputError(
                [
                    Finding(
                        _template_file(env, template_name),
                        _template_line(exc),
                        1,
                        f"cannot render: {detail}",
                    )
                ]
            ) from None
        # Templates are kept with LF in git; Jinja writes CR LF, but literal text keeps its own.
        text = text.replace("\r\n", "\n").replace("\n", "\r\n")
        try:
            files[path] = text.encode("ascii")
        except UnicodeEncodeError as exc:
            line = text[: exc.start].count("\n") + 1
            raise InputError(
                [
                    Finding(
                        path,
                        line,
                        1,
                        f"would not be 7-bit ASCII ({text[exc.start]!r}); check the templates",
                    )
                ]
            ) from None
    return files


def _template_file(env: jinja2.Environment, name: str) -> str:
    import jinja2

    try:
        source = env.loader.get_source(env, name)  # type: ignore[union-attr]
        return source[1] or name
    except (jinja2.TemplateNotFound, UnicodeDecodeError):
        return name


def _template_path(site_templates: Path | None, name: str) -> str:
    """The file `name` is read from: the site's folder when it has one, else the shipped."""
    if site_templates is not None and (site_templates / name).is_file():
        return str(site_templates / name)
    return str(builtin_templates() / name)


def _template_line(exc: Exception) -> int:
    """The template line of a rendering error, from the traceback Jinja rewrites."""
    tb = exc.__traceback__
    line = 1
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.endswith(".j2"):
            line = tb.tb_lineno
        tb = tb.tb_next
    return line
