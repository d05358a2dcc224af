"""The pictures of `krlgen verify --report DIR`: a timeline of one trial and rendered views of the
cell at its moments.

`TrialRecorder` is a tick hook: it logs what the controller commanded at each 12 ms tick (axes,
the gripper's valves) and renders the cell with PyBullet's TinyRenderer at the start, at each
interrupt firing, at the end of each feed (the tick the close valve switches on) and when the
program has ended. `write_pictures` draws `timeline.png` and the `view_<n>_<what>.png` files
with matplotlib (Agg), imported only here, so that a verification without a report never loads
it.

It also takes a small frame every REPLAY_EVERY ticks for `replay.gif`, a short animation of
the trial: each frame has the KRL line that was running, the barriers' states and the
interrupts that fired just before written under it. Only a report renders; a verification
without one costs nothing.

The latched `$POS_INT` of a firing is the TCP at the axes of the tick that detected it: a tick's
hooks run before the controller evaluates the interrupts' conditions, and the robot does not move
in between (verifier.controller.krc).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from krlgen.model.cell import Cell
from verifier.controller.kinematics import tcp_pose
from verifier.trial.verdict import Verdict

VIEW_SIZE_PX = (640, 480)  # width, height
REPLAY_SIZE_PX = (320, 240)  # a replay frame's picture
REPLAY_EVERY = 4  # ticks between two replay frames (48 ms on the KR C1)
REPLAY_FRAMES_MAX = 150  # more frames than this and every second one is dropped
REPLAY_CAPTION_PX = 58  # the text band under each frame
REPLAY_BEAM_COLOURS = {"detects": (220, 0, 0), "B1": (255, 150, 0), "B2": (50, 200, 50)}
REPLAY_FIRED_S = 0.25  # an interrupt is written on the frames of this long after it fired
INTERRUPT_GID = "interrupt"  # the gid of each firing's mark on the timeline
BROKEN_GID = "broken"  # the gid of each broken safety property's mark on the timeline

# Rendering colours (RGBA) of the cell's bodies; the cable's follows its surface.
CABLE_COLOURS = {
    "black_tape": (0.12, 0.12, 0.13, 1.0),
    "coloured_bundle": (0.85, 0.45, 0.10, 1.0),
    "white_pvc": (0.80, 0.80, 0.76, 1.0),
}
HOUSING_COLOUR = (0.35, 0.45, 0.60, 1.0)
JAW_COLOUR = (0.70, 0.72, 0.75, 1.0)
GALLOWS_COLOUR = (0.50, 0.35, 0.20, 1.0)


@dataclass(frozen=True)
class TickSample:
    """What the controller commanded at one tick, and the jaws' gap the cell measured."""

    t_s: float
    axes: tuple[float, ...]
    opening: bool
    closing: bool
    jaw_gap_mm: float | None  # None without a physical cell


@dataclass(frozen=True)
class Beam:
    """A light barrier's beam as drawn on a view: pixel end points and whether it detects."""

    name: str
    start_px: tuple[float, float]
    end_px: tuple[float, float]
    detects: bool


@dataclass
class View:
    """One rendered picture of the cell."""

    what: str  # start, interrupt_21, end_of_feed, after_grip, end
    t_s: float  # the simulated time the picture shows
    caption: str
    rgb: np.ndarray  # height x width x 3, uint8
    beams: list[Beam] = field(default_factory=list)


@dataclass
class ReplayFrame:
    """One frame of replay.gif: the picture and what is written under it."""

    t_s: float
    rgb: np.ndarray  # REPLAY_SIZE_PX, uint8
    line: str  # the KRL statement that ran last: "PICK_DLO.src:123  LIN P_TO"
    b1_on: bool
    b2_on: bool
    fired: tuple[str, ...]  # "23 at 1.236 s", the firings of the last REPLAY_FIRED_S
    beams: list[Beam] = field(default_factory=list)


@dataclass(frozen=True)
class Latch:
    """Where one interrupt firing latched $POS_INT (base frame, mm; eta and xi from the start)."""

    t_s: float
    number: int
    x_mm: float
    y_mm: float
    eta_mm: float
    xi_mm: float


class TrialRecorder:
    """Tick hook of a trial with a report: `attach` after the cell's own hook, `finish` after the
    run. Without a physical cell (`sim` None) it logs the ticks only."""

    def __init__(self, cell: Cell):
        self.cell = cell
        self.ticks: list[TickSample] = []
        self.views: list[View] = []
        self.events: list[dict] = []
        self.switches: list[tuple[str, float, bool]] = []
        self.trace: list[tuple[float, float, bool, float, bool]] = []
        self.initial_inputs: dict[int, bool] = {}
        self.initial_outputs: dict[int, bool] = {}
        self.tick_s = 0.0  # the controller's cycle, known once attached
        self.model = None
        self.thresholds: dict[str, float] = {}
        self._sim = None
        self._seen_events = 0
        self._closing = False
        self.frames: list[ReplayFrame] = []
        self.replay_every = REPLAY_EVERY  # ticks; doubles when the frames would be too many
        self._sources: dict[str, list[str]] = {}

    def attach(self, controller, sim=None) -> None:
        """Log `controller`'s ticks (and render `sim`): append after `sim.attach(controller)`."""
        io = self.cell.io
        self.model = controller.model
        self.tick_s = controller.tick_s
        self.initial_inputs = {i: controller.physical_input(i) for i in (io.b1_in, io.b2_in)}
        self.initial_outputs = {
            i: controller.outputs[i] for i in (io.gripper_open_out, io.gripper_close_out)
        }
        self._sim = sim
        if sim is not None:
            self.thresholds = {
                "b1_on": 1.0,  # the trace holds B1's excess gain
                "b1_off": 1.0 - sim.reflex.hysteresis,
                "b2_on": sim.one_way.blocked_share_on,
                "b2_off": sim.one_way.blocked_share_off,
            }
            _colour_cell(sim, self.cell)
            self.views.append(render_view(sim, self.cell, "start", "start: the gripper open"))
        controller.tick_hooks.append(self)

    def __call__(self, controller) -> None:
        io = self.cell.io
        sim = self._sim
        opening = controller.outputs[io.gripper_open_out]
        closing = controller.outputs[io.gripper_close_out]
        gap = sim.gripper.gap_m() * 1000.0 if sim is not None else None
        self.ticks.append(
            TickSample(controller.time_s, tuple(controller.main_run.axes), opening, closing, gap)
        )
        if sim is None:
            return
        self._view_new_firings(controller.events, controller.time_s)
        if (len(self.ticks) - 1) % self.replay_every == 0:
            self._take_frame(controller, sim)
        if closing and not opening and not self._closing:
            self.views.append(
                render_view(
                    sim,
                    self.cell,
                    "end_of_feed",
                    f"end of the feed: the close valve on at {controller.time_s:.3f} s",
                )
            )
        self._closing = closing and not opening

    def finish(self, controller, sim=None) -> None:
        """After the run: the events, the barriers' switchings and the last view."""
        self.events = list(controller.events)
        if sim is None:
            return
        self.switches = list(sim.switches)
        self.trace = list(sim.trace)
        self._view_new_firings(controller.events, controller.time_s)
        gripped = any(
            e["kind"] == "output" and e["index"] == self.cell.io.gripper_close_out and e["value"]
            for e in controller.events
        )
        what = "after_grip" if gripped else "end"
        caption = (
            f"after the grip: the program ended at {controller.time_s:.3f} s"
            if gripped
            else f"the program ended at {controller.time_s:.3f} s without a grip"
        )
        self.views.append(render_view(sim, self.cell, what, caption))

    def _take_frame(self, controller, sim) -> None:
        """A replay frame of now; past REPLAY_FRAMES_MAX, every second frame goes and the
        frames come half as often."""
        now = controller.time_s
        fired = tuple(
            f"{e['number']} at {e['t']:.3f} s"
            for e in controller.events
            if e["kind"] == "interrupt" and now - REPLAY_FIRED_S <= e["t"] <= now
        )
        view = render_view(sim, self.cell, "", "", size=REPLAY_SIZE_PX)
        line = self._line_text(controller.last_statement)
        frame = ReplayFrame(
            now, view.rgb, line, bool(sim.b1.on), bool(sim.b2.on), fired, view.beams
        )
        self.frames.append(frame)
        if len(self.frames) > REPLAY_FRAMES_MAX:
            self.frames = self.frames[::2]
            self.replay_every *= 2

    def _line_text(self, where) -> str:
        """`FILE:LINE  statement` of the controller's last statement, '' before the first."""
        if where is None:
            return ""
        file, line, _ = where
        if file not in self._sources:
            from verifier.krl.parser import decode_source

            try:
                self._sources[file] = decode_source(Path(file).read_bytes()).splitlines()
            except OSError:
                self._sources[file] = []
        lines = self._sources[file]
        text = lines[line - 1].strip() if 0 < line <= len(lines) else ""
        return f"{Path(file).name}:{line}  {text}"

    def _view_new_firings(self, events: list[dict], now_s: float) -> None:
        # Firings of the last tick are seen at this one: the picture is one tick after them.
        fresh = [e for e in events[self._seen_events :] if e["kind"] == "interrupt"]
        self._seen_events = len(events)
        shot = None
        for e in fresh:
            caption = f"interrupt {e['number']} fired at {e['t']:.3f} s (seen {now_s:.3f} s)"
            shot = shot or render_view(self._sim, self.cell, "", "")
            self.views.append(
                View(f"interrupt_{e['number']}", shot.t_s, caption, shot.rgb, shot.beams)
            )

    # --- what the log says -------------------------------------------------------------------

    def tcp_mm(self) -> np.ndarray:
        """The TCP position (base frame of the cell, mm) at each logged tick, n x 3."""
        base, tool = self.cell.robot.base.frame, self.cell.robot.tool.frame
        poses = [tcp_pose(self.model, s.axes, base, tool) for s in self.ticks]
        return np.array([[p.x, p.y, p.z] for p in poses]).reshape(-1, 3)

    def along_eta_xi_mm(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The logged ticks' times (s) and the TCP's way from its start along eta and xi (mm)."""
        times = np.array([s.t_s for s in self.ticks])
        positions = self.tcp_mm()
        rel = positions - positions[:1] if len(positions) else positions
        return times, rel @ np.array(self.cell.eta), rel @ np.array(self.cell.xi)

    def speeds_m_s(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gripper's speed along eta and xi (m/s) over each tick, at the tick's end (s)."""
        times, eta, xi = self.along_eta_xi_mm()
        if len(times) < 2:
            return times[:0], eta[:0], xi[:0]
        dt_ms = np.diff(times) * 1000.0
        return times[1:], np.diff(eta) / dt_ms, np.diff(xi) / dt_ms

    def latches(self) -> list[Latch]:
        """Where each interrupt firing of the run latched $POS_INT."""
        times = [s.t_s for s in self.ticks]
        positions = self.tcp_mm()
        _, along_eta, along_xi = self.along_eta_xi_mm()
        out = []
        for e in self.events:
            if e["kind"] != "interrupt":
                continue
            k = int(np.argmin([abs(t - e["t"]) for t in times]))
            x, y = float(positions[k][0]), float(positions[k][1])
            out.append(Latch(e["t"], e["number"], x, y, float(along_eta[k]), float(along_xi[k])))
        return out


# --- rendering -----------------------------------------------------------------------------


def _colour_cell(sim, cell: Cell) -> None:
    """Colours for the pictures (the physics does not see them)."""

    cid = sim.client
    colour = CABLE_COLOURS.get(cell.cable.surface, CABLE_COLOURS["coloured_bundle"])
    if sim.cable is not None:
        for link in range(-1, sim.cable.n):
            cid.changeVisualShape(sim.cable.body, link, rgbaColor=colour)
    cid.changeVisualShape(sim.gripper.body, sim.gripper.TCP, rgbaColor=HOUSING_COLOUR)
    for link in sim.gripper.JAWS:
        cid.changeVisualShape(sim.gripper.body, link, rgbaColor=JAW_COLOUR)
    cid.changeVisualShape(sim.gallows, -1, rgbaColor=GALLOWS_COLOUR)


def render_view(sim, cell: Cell, what: str, caption: str, size=VIEW_SIZE_PX) -> View:
    """The cell now, seen from the side of the feed with the gripper and the cable in the
    picture, with B1's line of sight and B2's beam; `size` (width, height) in pixels."""
    from verifier.cell.bullet import pb

    r, p = sim.gripper.tcp()
    cable = sim.cable.point_at_height(float(p[2])) if sim.cable is not None else None
    cable_at = np.array([cable[0], cable[1], p[2]]) if cable is not None else p
    target = (p + cable_at) / 2
    spread = float(np.linalg.norm(cable_at - p))
    distance = min(1.5, max(0.6, 2.0 * spread + 0.4))
    rb = np.array(cell.robot.base.frame.rotation)
    eta, xi = rb @ np.array(cell.eta), rb @ np.array(cell.xi)
    look = -0.8 * eta - 0.6 * xi + np.array([0.0, 0.0, 0.8])
    eye = target + distance * look / np.linalg.norm(look)
    width, height = size
    view = pb.computeViewMatrix(eye.tolist(), target.tolist(), [0.0, 0.0, 1.0])
    projection = pb.computeProjectionMatrixFOV(45.0, width / height, 0.02, 5.0)
    _, _, rgba, _, _ = sim.client.getCameraImage(
        width,
        height,
        view,
        projection,
        renderer=pb.ER_TINY_RENDERER,
        lightDirection=(eye - target + [0.0, 0.0, 1.0]).tolist(),
        shadow=0,
        flags=pb.ER_NO_SEGMENTATION_MASK,
    )
    rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()

    # PyBullet's matrices are column-major: transposed, they map world points to clip space.
    to_clip = np.array(projection).reshape(4, 4).T @ np.array(view).reshape(4, 4).T

    def pixel(point: np.ndarray) -> tuple[float, float]:
        clip = to_clip @ np.append(point, 1.0)
        ndc = clip[:3] / clip[3]
        return (float((ndc[0] + 1) / 2 * width), float((1 - ndc[1]) / 2 * height))

    from verifier.cell.ideal_cell import IdealCell

    geometry = IdealCell(cell)
    lens = np.array(geometry.lens_tool) / 1000.0
    sight = np.array(geometry.sight_tool)
    far = lens + sight * cell.barriers.b1.range_max / 1000.0
    reach = cell.gripper.aperture / 2000.0 + 0.001
    z = cell.barriers.b2.offset_xi / 1000.0
    beams = [
        Beam("B1", pixel(r @ lens + p), pixel(r @ far + p), bool(sim.b1.on)),
        Beam(
            "B2",
            pixel(r @ np.array([0.0, reach, z]) + p),
            pixel(r @ np.array([0.0, -reach, z]) + p),
            bool(sim.b2.on),
        ),
    ]
    return View(what, float(sim.time_s), caption, rgb, beams)


# --- drawing -------------------------------------------------------------------------------


def write_pictures(folder: Path, verdict: Verdict, recorder: TrialRecorder) -> list[Path]:
    """timeline.png and the views into `folder`; the files written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    written = []
    figure = timeline_figure(verdict, recorder)
    FigureCanvasAgg(figure)
    path = folder / "timeline.png"
    figure.savefig(path, dpi=100)
    written.append(path)
    for n, view in enumerate(recorder.views, 1):
        path = folder / f"view_{n}_{view.what}.png"
        figure = view_figure(view)
        FigureCanvasAgg(figure)
        figure.savefig(path, dpi=100)
        written.append(path)
    if recorder.frames:
        path = folder / "replay.gif"
        write_replay(path, recorder.frames, recorder.replay_every * recorder.tick_s)
        written.append(path)
    return written


def write_replay(path: Path, frames: list[ReplayFrame], interval_s: float) -> None:
    """replay.gif: the frames in simulated time, each with its text band: the time and the KRL
    line that ran last, the barriers (a detecting one in red), the interrupts just fired."""
    from PIL import Image, ImageDraw

    images = []
    for frame in frames:
        height, width = frame.rgb.shape[:2]
        image = Image.new("RGB", (width, height + REPLAY_CAPTION_PX), (255, 255, 255))
        image.paste(Image.fromarray(frame.rgb), (0, 0))
        draw = ImageDraw.Draw(image)
        for beam in frame.beams:
            colour = REPLAY_BEAM_COLOURS["detects" if beam.detects else beam.name]
            draw.line([beam.start_px, beam.end_px], fill=colour, width=1)
        y = height + 3
        draw.text((4, y), f"{frame.t_s:6.3f} s  {frame.line}"[:60], fill=(0, 0, 0))
        x = 4
        for name, on in (("B1", frame.b1_on), ("B2", frame.b2_on)):
            text = f"{name} {'on' if on else 'off'}"
            draw.text((x, y + 18), text, fill=(200, 0, 0) if on else (90, 90, 90))
            x += 60
        if frame.fired:
            draw.text((4, y + 36), "interrupt " + ", ".join(frame.fired)[:56], fill=(0, 0, 160))
        images.append(image.convert("P", palette=Image.Palette.ADAPTIVE))
    duration_ms = max(20, round(interval_s * 1000))
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=duration_ms, loop=0, optimize=False
    )


def view_figure(view: View):
    """One view with its caption and the barriers' beams (red: detecting)."""
    from matplotlib.figure import Figure

    height, width = view.rgb.shape[:2]
    figure = Figure(figsize=(width / 100, height / 100 + 0.35))
    axes = figure.add_axes((0, 0, 1, height / (height + 35)))
    axes.imshow(view.rgb, interpolation="nearest")
    for beam in view.beams:
        (x0, y0), (x1, y1) = beam.start_px, beam.end_px
        colour = "red" if beam.detects else ("orange" if beam.name == "B1" else "limegreen")
        axes.plot([x0, x1], [y0, y1], color=colour, lw=1.5, alpha=0.9)
        axes.annotate(beam.name, (x1, y1), color=colour, fontsize=8)
    axes.set_xlim(0, width)
    axes.set_ylim(height, 0)
    axes.set_axis_off()
    figure.text(
        0.01,
        1 - 0.3 / (height / 100 + 0.35),
        f"t = {view.t_s:.3f} s   {view.caption}",
        fontsize=9,
        va="bottom",
    )
    return figure


def timeline_figure(verdict: Verdict, recorder: TrialRecorder):
    """The trial over time: B1 and B2 as the sensors see them, the inputs as the controller sees
    them with the interrupt firings, the TCP along eta and xi with the $POS_INT latches, the
    gripper's speed, and the gripper's valves and jaws."""
    from matplotlib.figure import Figure

    cell = recorder.cell
    io = cell.io
    events = recorder.events or verdict.events
    end_s = max([verdict.cycle_time_s] + [s.t_s for s in recorder.ticks])
    figure = Figure(figsize=(11, 13), layout="constrained")
    rows = figure.subplots(6, 1, sharex=True)
    b1_light, b2_beam, inputs, position, speed, gripper = rows
    figure.suptitle(
        f"krlgen verify, seed {verdict.seed}: outcome {verdict.outcome}, "
        f"PICK_RESULT {verdict.program_result} ({verdict.program_result_name}), "
        f"cycle {verdict.cycle_time_s:.3f} s"
    )

    # B1 and B2 as the sensors see them: the signal, the thresholds, the output (shaded).
    trace = np.array(recorder.trace).reshape(-1, 5)
    b1_light.plot(trace[:, 0], trace[:, 1], color="tab:orange", lw=1, label="B1 excess gain")
    b2_beam.plot(trace[:, 0], trace[:, 3], color="tab:green", lw=1, label="B2 beam covered")
    for axes, name, on, off in (
        (b1_light, "B1", "b1_on", "b1_off"),
        (b2_beam, "B2", "b2_on", "b2_off"),
    ):
        if recorder.thresholds:
            axes.axhline(recorder.thresholds[on], color="grey", ls="--", lw=0.8, label="on")
            axes.axhline(recorder.thresholds[off], color="grey", ls=":", lw=0.8, label="off")
        for begin, end in _spans(
            [(t, v) for barrier, t, v in recorder.switches if barrier == name], False, end_s
        ):
            axes.axvspan(begin, end, color="tab:red", alpha=0.15, lw=0)
        axes.legend(loc="center left", fontsize=7)
    b1_light.set_ylabel("B1 (sensor)\nexcess gain")
    b2_beam.set_ylabel("B2 (sensor)\nshare blocked")
    b2_beam.set_ylim(-0.05, 1.05)

    # The inputs as the controller sees them, and the firings.
    lanes = {io.b1_in: 1.5, io.b2_in: 0.0}
    for index, lane in lanes.items():
        changes = [
            (e["t"], e["value"]) for e in events if e["kind"] == "input" and e["index"] == index
        ]
        t, v = _steps(changes, recorder.initial_inputs.get(index, False), end_s)
        inputs.step(t, lane + np.array(v, dtype=float), where="post", color="tab:blue")
    inputs.set_yticks([0.5, 2.0], [f"$IN[{io.b2_in}] B2", f"$IN[{io.b1_in}] B1"])
    inputs.set_ylim(-0.3, 3.4)
    for e in events:
        if e["kind"] != "interrupt":
            continue
        inputs.axvline(e["t"], color="tab:purple", lw=1, ls="--", gid=INTERRUPT_GID)
        inputs.annotate(
            str(e["number"]), (e["t"], 3.0), color="tab:purple", fontsize=8, ha="center"
        )
    inputs.set_ylabel("controller\ninputs, interrupts")

    # The TCP along eta and xi, with the latched $POS_INT of each firing.
    times, along_eta, along_xi = recorder.along_eta_xi_mm()
    position.plot(times, along_eta, color="tab:blue", lw=1, label="TCP along eta")
    position.plot(times, along_xi, color="tab:brown", lw=1, label="TCP along xi")
    for latch in recorder.latches():
        position.plot(latch.t_s, latch.eta_mm, "v", color="tab:blue", ms=6)
        position.plot(latch.t_s, latch.xi_mm, "^", color="tab:brown", ms=6)
        position.annotate(
            f"{latch.number}",
            (latch.t_s, max(latch.eta_mm, latch.xi_mm)),
            textcoords="offset points",
            xytext=(0, 6),
            fontsize=7,
            ha="center",
        )
    position.plot([], [], "v", color="grey", label="$POS_INT latched")
    position.set_ylabel("TCP from start\n(mm)")
    position.legend(loc="upper left", fontsize=7)

    # The gripper's speed along eta and xi.
    ends, v_eta, v_xi = recorder.speeds_m_s()
    speed.step(ends, v_eta, where="pre", color="tab:blue", lw=1, label="along eta")
    speed.step(ends, v_xi, where="pre", color="tab:brown", lw=1, label="along xi")
    speed.axhline(0.0, color="grey", lw=0.5)
    speed.set_ylabel("gripper speed\n(m/s)")
    speed.legend(loc="upper left", fontsize=7)

    # The gripper: its valves (outputs) and the jaws' gap the cell measured.
    for index, lane, name in (
        (io.gripper_open_out, 1.5, "open"),
        (io.gripper_close_out, 0.0, "close"),
    ):
        changes = [
            (e["t"], e["value"]) for e in events if e["kind"] == "output" and e["index"] == index
        ]
        t, v = _steps(changes, recorder.initial_outputs.get(index, False), end_s)
        gripper.step(t, lane + np.array(v, dtype=float), where="post", color="tab:blue")
    gripper.set_yticks(
        [0.5, 2.0], [f"$OUT[{io.gripper_close_out}] close", f"$OUT[{io.gripper_open_out}] open"]
    )
    gripper.set_ylim(-0.3, 2.8)
    gaps = [(s.t_s, s.jaw_gap_mm) for s in recorder.ticks if s.jaw_gap_mm is not None]
    if gaps:
        jaws = gripper.twinx()
        jaws.plot(*zip(*gaps), color="tab:grey", lw=1)
        jaws.set_ylabel("jaw gap (mm)", color="tab:grey")
        jaws.set_ylim(0, cell.gripper.aperture * 1.1)
    gripper.set_ylabel("gripper\nvalves")
    gripper.set_xlabel("time (s)")
    gripper.set_xlim(0, end_s)
    for axes in rows:
        axes.grid(True, axis="x", lw=0.3)
    # Each safety property broken, at the moment it broke, with the KRL line running then.
    for p in verdict.properties:
        if p.held or p.at_s is None:
            continue
        for axes in rows:
            axes.axvline(p.at_s, color="tab:red", lw=1.2, gid=BROKEN_GID)
        label = f"{p.name} broken" + (f"\n{p.line}" if p.line else "")
        b1_light.annotate(
            label,
            (p.at_s, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -3),
            textcoords="offset points",
            va="top",
            fontsize=7,
            color="tab:red",
        )
    return figure


def _steps(changes: list[tuple[float, bool]], initial: bool, end_s: float):
    """A step line (times, values) of a signal that starts at `initial` and changes."""
    times, values = [0.0], [initial]
    for t, v in changes:
        times.append(t)
        values.append(v)
    times.append(max(end_s, times[-1]))
    values.append(values[-1])
    return times, values


def _spans(changes: list[tuple[float, bool]], initial: bool, end_s: float):
    """The (begin, end) intervals in which a signal is on."""
    spans, since = [], 0.0 if initial else None
    for t, v in changes:
        if v and since is None:
            since = t
        elif not v and since is not None:
            spans.append((since, t))
            since = None
    if since is not None:
        spans.append((since, end_s))
    return spans


def _model_spread(ax, summaries: list[dict]) -> None:
    """With --model-uncertainty: beside each condition's S bar, the S rate in the lower and the
    upper third of the range of the parameter that moves it most (what the model does not know,
    next to what the trials cannot tell)."""
    shown = False
    for x, s in enumerate(summaries):
        rows = s.get("model_uncertainty", {}).get("parameters", [])
        row = next(
            (r for r in rows if r["low"]["S"] is not None and r["high"]["S"] is not None), None
        )
        if row is None:
            continue
        ends = [100.0 * row["low"]["S"], 100.0 * row["high"]["S"]]
        ax.plot([x + 0.3, x + 0.3], ends, color="#1f5fa8", linestyle="--", linewidth=1.5)
        ax.plot([x + 0.3], [ends[0]], marker="v", color="#1f5fa8")
        ax.plot([x + 0.3], [ends[1]], marker="^", color="#1f5fa8")
        ax.annotate(
            row["key"].removeprefix("simulation."),
            (x + 0.27, max(ends) - 4),
            fontsize=7,
            color="#1f5fa8",
            ha="right",
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1},
        )
        shown = True
    if shown:
        ax.plot(
            [],
            [],
            color="#1f5fa8",
            linestyle="--",
            marker="^",
            label="S, low (v) / high (^) third\nof a model range",
        )


def write_sweep_pictures(folder: Path, conditions) -> list[Path]:
    """`outcomes.png` (stacked S/f/U bars per condition, as in the paper's figures, with the 95 %
    interval of S) and `errors.png` (histograms of the grasp error along eta and xi)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    summaries = [c.summary() for c in conditions]
    labels = [
        ", ".join(f"{k.split('.')[-1]}={v}" for k, v in c.vary.items()) or "cell"
        for c in conditions
    ]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * len(conditions) + 2), 4.5), dpi=100)
    bottom = np.zeros(len(conditions))
    colours = {"S": "#3a8d3a", "f": "#e3a21a", "U": "#c0392b"}
    names = {"S": "S successful", "f": "f false", "U": "U unsuccessful"}
    for outcome in ("S", "f", "U"):
        share = np.array([100.0 * (s["rates"][outcome] or 0.0) for s in summaries])
        ax.bar(labels, share, bottom=bottom, color=colours[outcome], label=names[outcome])
        bottom += share
    low = [100.0 * s["ci95"]["S"][0] for s in summaries]
    high = [100.0 * s["ci95"]["S"][1] for s in summaries]
    rate = [100.0 * (s["rates"]["S"] or 0.0) for s in summaries]
    ax.errorbar(
        labels,
        rate,
        yerr=[np.subtract(rate, low), np.subtract(high, rate)],
        fmt="none",
        ecolor="black",
        capsize=4,
        label="S, 95 % interval",
    )
    _model_spread(ax, summaries)
    trials = [sum(s["counts"].values()) for s in summaries]
    ax.set_ylabel("trials (%)")
    ax.set_ylim(0, 105)
    counts = f"{min(trials)}" if min(trials) == max(trials) else f"{min(trials)}..{max(trials)}"
    ax.set_title(f"outcomes per condition ({counts} trials each)")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    outcomes = folder / "outcomes.png"
    fig.savefig(outcomes)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), dpi=100, sharey=True)
    for axis, key in zip(axes, ("eta", "xi")):
        for label, c in zip(labels, conditions):
            values = [r.grasp_error_mm[key] for r in c.results if r.grasp_error_mm]
            if values:
                axis.hist(values, bins=15, alpha=0.6, label=label)
        axis.set_xlabel(f"grasp error along {key} (mm)")
        axis.axvline(0.0, color="black", linewidth=0.8)
    axes[0].set_ylabel("trials")
    if axes[0].get_legend_handles_labels()[1]:  # no trial picked anything: nothing to name
        axes[0].legend(fontsize=8)
    else:
        axes[0].text(
            0.5, 0.5, "no trial picked the cable", transform=axes[0].transAxes, ha="center"
        )
    fig.tight_layout()
    errors = folder / "errors.png"
    fig.savefig(errors)
    plt.close(fig)
    return [outcomes, errors]
