"""The paper's results, reproduced on the emulator: step, rhombus, timing and track.

Each experiment drives a clock-injected ``Emulator`` (no threads, as fast as the CPU allows),
commands it through the protocol where the platform offers a command, and measures through the
protocol too: everything comes from the decoded ATTITUDE, FLOW and STEREO_FRAME streams, the
scene's ground truth being used only for the tracking error. A result
(``experiment_result``) holds a summary (each figure next to the paper's, with the tolerance
the tests hold it to) and time series, written as CSV files; ``experiment_plots`` draws the
PNG (matplotlib, no Qt).

- ``step``: a unit step on each axis (paper Fig. 14): fitted first-order time constant,
  overshoot.
- ``rhombus``: the platform moved along a rhombus with the flow measured against the starting
  frame (Fig. 15): the trace, its low-pass, and how far it strays from it.
- ``timing``: frame acquisition time and rate from the frame timestamps (Table I, eq. 15-16)
  and the end-to-end latency from a frame's start to the correction applied (Table II).
- ``track``: a person crossing the field at increasing angular speeds with tracking on: the
  tracking error over time and the fastest speed still tracked.

Pure computation on the caller's thread.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.camera import FOV_DEG
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import NS_PER_S, build_platform
from eyes_of_gui.sim.device.binding import RC_PERIOD_NS
from eyes_of_gui.sim.experiment_result import ExperimentResult, Figure, Series
from eyes_of_gui.sim.gimbal import GimbalAxis
from eyes_of_gui.sim.photos import PHOTOS, available_photos
from eyes_of_gui.sim.scene import SceneOptions
from eyes_of_gui.sim.targets import rhombus_offsets
from eyes_of_gui.step_fit import fit_first_order

logger = logging.getLogger(__name__)

PAPER_FRAME_MS = 211.3
PAPER_FPS = 4.732
PAPER_LATENCY_MS = 450.0
PAPER_YAW_TAU_MS = 154.0
TRACKED_ERROR_PX = 2.0
"""A target counts as tracked while it stays within this many pixels of where it started."""
NAMES = ("step", "rhombus", "timing", "track")


def tracked_error_limit_deg(config: EmulatorConfig) -> float:
    """``TRACKED_ERROR_PX`` in degrees, at the nominal pixel angle FOV / width."""
    return TRACKED_ERROR_PX * (FOV_DEG / config.sensor_timing().width)


class _Session:
    """An emulator with a host-side decoder: commands in, decoded streams out."""

    def __init__(self, config: EmulatorConfig) -> None:
        self.emu = build_platform(config)
        self.decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
        self.seq = 0
        self.attitude: list[m.Attitude] = []
        self.flows: list[m.FlowReport] = []
        self.frames: list[tuple[int, int, int]] = []
        self.replies: list[m.Message] = []

    def command(self, command: m.Command) -> None:
        self.seq += 1
        self.emu.write(framing.encode(command, self.seq))

    def run(self, duration_s: float, every: Callable[[float], None] | None = None,
            dt_s: float = 0.05) -> None:
        """Advance ``duration_s``, draining the output every ``dt_s`` (calling ``every``)."""
        end_ns = self.emu.t_ns + round(duration_s * NS_PER_S)
        step_ns = round(dt_s * NS_PER_S)
        while self.emu.t_ns < end_ns:
            self.emu.advance_to(min(end_ns, self.emu.t_ns + step_ns))
            self.drain()
            if every is not None:
                every(self.emu.t_s)

    def drain(self) -> None:
        for decoded in self.decoder.feed(self.emu.read()):
            message = decoded.message
            if isinstance(message, m.Attitude):
                self.attitude.append(message)
            elif isinstance(message, m.FlowReport):
                self.flows.append(message)
            elif isinstance(message, m.StereoFrame):
                self.frames.append((message.frame_id, message.t_start_us, message.t_end_us))
            elif isinstance(message, (m.Ack, m.Nak, m.ParamValue, m.PidValues)):
                self.replies.append(message)

    def attitude_arrays(self) -> dict[str, np.ndarray]:
        rows = self.attitude
        return {
            "t_s": np.array([a.t_us for a in rows], dtype=np.float64) * 1e-6,
            "pitch_deg": np.array([a.pitch_deg for a in rows]),
            "roll_deg": np.array([a.roll_deg for a in rows]),
            "yaw_deg": np.array([a.yaw_deg for a in rows]),
        }


# ---------------------------------------------------------------------- step

STEP_DIRECTIONS = {GimbalAxis.PITCH: m.Direction.N, GimbalAxis.ROLL: m.Direction.CW,
                   GimbalAxis.YAW: m.Direction.E}
STEP_DELAY_MAX_S = RC_PERIOD_NS / NS_PER_S
"""How late after the command the fit may place the step: the set-point changes on the next
50 Hz RC frame. A wider search lets the fit trade the critically damped response's slow start
for dead time and shortens tau (a 0.3 s search gives yaw 108 ms instead of 153)."""


def run_step(seed: int = 1, step_deg: float = 5.0, window_s: float = 1.5) -> ExperimentResult:
    """A step of ``step_deg`` on each axis in turn, recorded by the 10 ms ATTITUDE stream.

    The procedure a host can run on the hardware, all through the protocol (the app's step test
    does the same): SET_PARAM SPEED_LIMIT_DPS 0 (the STorM32 takes a set-point change at once,
    a unit step, instead of slewing it at the RC speed limit), MOVE by the step, record, fit a
    first-order response from the level before the command with the start searched up to
    ``STEP_DELAY_MAX_S`` later (the set-point changes on the next 50 Hz RC frame), restore the
    speed limit.
    """
    config = EmulatorConfig(seed=seed)
    result = ExperimentResult("step", "Unit step response per axis (paper Fig. 14)",
                              config=config.to_query() or "defaults")
    columns: dict[str, np.ndarray] = {}
    for axis in (GimbalAxis.PITCH, GimbalAxis.ROLL, GimbalAxis.YAW):
        session = _Session(config)
        session.run(0.4)
        session.command(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 0))
        session.run(0.1)
        t_step = session.emu.t_s
        session.command(m.Move(int(STEP_DIRECTIONS[axis]), round(step_deg * 100)))
        session.run(window_s)
        session.command(m.SetParam(m.ParamId.SPEED_LIMIT_DPS,
                                   m.PARAMS[m.ParamId.SPEED_LIMIT_DPS].default))
        session.run(0.05)
        att = session.attitude_arrays()
        name = axis.name.lower()
        t = att["t_s"] - t_step
        y = att[f"{name}_deg"]
        keep = t <= window_s
        t, y = t[keep], y[keep]
        before = y[t < 0]
        base = float(before[-5:].mean()) if before.size else 0.0
        after = t >= 0
        fit = fit_first_order(t, y - base, 0.0, t0_search_s=(0.0, STEP_DELAY_MAX_S), y0=0.0)
        tau = fit.tau_s if fit is not None else math.nan
        amplitude = fit.amplitude if fit is not None else 0.0
        dead = fit.t0_s if fit is not None else math.nan
        response = (y - base) / step_deg
        # Integral action brings the axis to the setpoint itself, so overshoot is relative to it.
        overshoot = max(0.0, float(response[after].max()) - 1.0)
        rise = float(t[after][np.argmax(response[after] >= 0.632)]) - dead
        tol = 0.05 if axis == GimbalAxis.YAW else None
        paper = PAPER_YAW_TAU_MS if axis == GimbalAxis.YAW else None
        note = "paper: pitch and roll similar, yaw a bit higher" if axis != GimbalAxis.YAW else ""
        result.figures.append(Figure(f"{name} time constant", tau * 1000, "ms", paper, tol, note))
        result.figures.append(Figure(f"{name} overshoot", overshoot * 100, "%", None, None,
                                     "about critically damped"))
        result.figures.append(Figure(f"{name} 63% rise time", rise * 1000, "ms", None, None,
                                     "after the fitted start"))
        result.figures.append(Figure(f"{name} fitted gain", amplitude / step_deg, "1"))
        result.figures.append(Figure(f"{name} step applied after", dead * 1000, "ms", None, None,
                                     "MOVE to the set-point change: the next RC frame"))
        shifted = t - dead
        if not columns:
            columns["t_s"] = shifted
        count = min(len(columns["t_s"]), len(response))
        columns = {k: v[:count] for k, v in columns.items()}
        columns[f"{name}_response"] = np.interp(columns["t_s"], shifted, response)
        columns[f"{name}_fit"] = (1.0 - np.exp(-np.clip(columns["t_s"], 0, None) / tau)) * (
            amplitude / step_deg)
    result.series["response"] = Series(columns)
    return result


# ---------------------------------------------------------------------- rhombus


def _low_pass(values: np.ndarray, width: int) -> np.ndarray:
    """Zero-phase moving average over ``width`` samples (edges use what is there)."""
    values = np.asarray(values, dtype=np.float64)
    if width <= 1 or values.size == 0:
        return values.copy()
    kernel = np.ones(width)
    sums = np.convolve(values, kernel, mode="same")
    counts = np.convolve(np.ones_like(values), kernel, mode="same")
    return sums / counts


def run_rhombus(seed: int = 1, half_diagonal_deg: float = 3.0, period_s: float = 12.0,
                move_every_s: float = 0.1) -> ExperimentResult:
    """The platform driven along a rhombus by MOVE commands, flow against the starting frame."""
    config = EmulatorConfig(seed=seed, scene=SceneOptions(name="lab"))
    result = ExperimentResult("rhombus", "Flow while following a rhombus (paper Fig. 15)",
                              config=config.to_query() or "defaults")
    session = _Session(config)
    session.run(0.6)
    session.command(m.SetReference())
    session.run(0.6)
    start_s = session.emu.t_s
    commanded = [0.0, 0.0]
    pixel_deg = session.emu.firmware.pixel_deg

    def drive(now_s: float) -> None:
        yaw, pitch = rhombus_offsets(np.array([(now_s - start_s) / period_s]), half_diagonal_deg)
        for index, (target, north, south) in enumerate(
                ((float(yaw[0]), m.Direction.E, m.Direction.W),
                 (float(pitch[0]), m.Direction.N, m.Direction.S))):
            step_cdeg = round((target - commanded[index]) * 100)
            if step_cdeg:
                session.command(m.Move(int(north if step_cdeg > 0 else south), abs(step_cdeg)))
                commanded[index] += step_cdeg / 100.0

    session.run(period_s + 1.5, every=drive, dt_s=move_every_s)
    flows = [f for f in session.flows if f.t_us * 1e-6 >= start_s - 0.3]
    t = np.array([f.t_us for f in flows], dtype=np.float64) * 1e-6 - start_s
    dx = np.array([f.fused_dx for f in flows])
    dy = np.array([f.fused_dy for f in flows])
    yaw, pitch = rhombus_offsets(np.clip(t, 0, None) / period_s, half_diagonal_deg)
    # Turning right moves the content left; looking up moves it down.
    expected_dx = -yaw / pixel_deg
    expected_dy = pitch / pixel_deg
    width = 5
    dx_lp, dy_lp = _low_pass(dx, width), _low_pass(dy, width)
    scale_x = float(np.dot(dx, expected_dx) / max(np.dot(expected_dx, expected_dx), 1e-12))
    scale_y = float(np.dot(dy, expected_dy) / max(np.dot(expected_dy, expected_dy), 1e-12))
    corr = float(np.corrcoef(np.concatenate((dx, dy)),
                             np.concatenate((expected_dx, expected_dy)))[0, 1])
    wobble = float(np.sqrt(np.mean((dx - dx_lp) ** 2 + (dy - dy_lp) ** 2)))
    end = t > period_s + 0.5
    result.figures += [
        Figure("frames", float(len(t)), "1"),
        Figure("correlation with the rhombus", corr, "1", None, None, "1 = the ideal trace"),
        Figure("dx gain vs FOV/width", scale_x, "1", None, None,
               "<1: the flow reads less than the nominal 5.6 deg/px"),
        Figure("dy gain vs FOV/width", scale_y, "1"),
        Figure("rms around the low-pass", wobble, "px", None, None,
               "mechanical oscillations and noise (paper: fluctuates around the filtered data)"),
        Figure("flow at the end", float(np.hypot(dx[end], dy[end]).mean()) if end.any() else 0.0,
               "px", None, None, "paper: back to zero where it started"),
    ]
    result.series["trace"] = Series({
        "t_s": t, "dx_px": dx, "dy_px": dy, "dx_lowpass_px": dx_lp, "dy_lowpass_px": dy_lp,
        "expected_dx_px": expected_dx, "expected_dy_px": expected_dy,
    })
    return result


# ---------------------------------------------------------------------- timing

CONTROLS: dict[str, int] = {"paper": 0, "predictive": 1}
"""The tracking-law profiles and their TRACK_CONTROL values."""
METHODS: dict[str, tuple[int, int]] = {"paper": (0, 0), "refined": (1, 0), "region": (0, 1)}
"""How the target is measured, as (FLOW_METHOD, TRACK_TARGET): the paper's flow, the refined
flow (both of the whole window), or the moving region (the predictive law only)."""
PROFILES = (("paper", "paper"), ("paper", "refined"), ("predictive", "paper"),
            ("predictive", "refined"), ("predictive", "region"))
"""(law, measurement) pairs the track experiment compares; the last is the default profile."""
DEFAULT_PROFILE = PROFILES[-1]
METHOD_WORDS = {"paper": "paper flow", "refined": "refined flow", "region": "moving region"}
"""How the summary names each way of measuring the target."""
LATENCY_PHASES = 16
"""Events spread evenly over one frame period (an event does not wait for the frame clock)."""
LATENCY_STEP_DEG = 4.0
LATENCY_SHARE = 0.632
"""Latency ends when the platform has made this share (one time constant) of its correction."""


LATENCY_CASES = (("paper", "sun"), ("paper", "walker"), ("predictive", "walker"))
"""(profile, scene) pairs the latency is measured for: the paper profile on a light source
(the figure held to Table II) and on a person, the predictive profile on a person."""
_SCENE_WORDS = {"sun": "light source", "walker": "person"}


def _latency_run(seed: int, control: str, scene: str, phase: float, step_deg: float
                 ) -> tuple[float, float, _Session, float]:
    """One event at ``phase`` (0..1) of a frame period: (latency to 63 % of the correction
    commanded for it, to 63 % of the step; the session; the event time), in seconds."""
    frame_s = EmulatorConfig(seed=seed).sensor_timing().frame_s
    t_jump = (15 + phase) * frame_s + 1e-6
    config = EmulatorConfig(seed=seed, mode="tracking",
                            scene=SceneOptions(name=scene, path="step", amplitude_deg=step_deg,
                                               start_s=t_jump))
    session = _Session(config)
    session.command(m.SetParam(m.ParamId.TRACK_CONTROL, CONTROLS[control]))
    session.run(t_jump + 2.0)
    att = session.attitude_arrays()
    t, yaw = att["t_s"], att["yaw_deg"]
    base = float(yaw[(t < t_jump) & (t > t_jump - 0.2)].mean())
    moved = yaw - base
    first = next((f for f in session.flows if f.t_us * 1e-6 > t_jump
                  and abs(f.correction_yaw_cdeg) >= 10 * step_deg), None)

    def reached(level: float) -> float:
        hit = np.nonzero((t >= t_jump) & (np.sign(level) * moved >= abs(level)))[0]
        return float(t[hit[0]] - t_jump) if hit.size else math.nan

    correction = first.correction_yaw_deg if first is not None else math.nan
    return (reached(LATENCY_SHARE * correction), reached(LATENCY_SHARE * step_deg), session,
            t_jump)


def run_timing(seed: int = 1, frames: int = 30, step_deg: float = LATENCY_STEP_DEG,
               phases: int = LATENCY_PHASES, board: str = "host") -> ExperimentResult:
    """Frame time and rate from STEREO_FRAME timestamps; the end-to-end latency of a tracked
    step (docs/tracking.md, "Latency"): a light source jumps ``step_deg`` at ``phases``
    moments spread over a frame period; for each, the time from the jump until the IMU yaw has
    made 63 % of the correction the law commanded for it (the first FLOW report after the jump
    with a correction over 10 % of the step), averaged; in the paper profile (TRACK_CONTROL 0,
    the STorM32's 40 deg/s RC speed limit) on a light source and a person, and in the
    predictive one on a person (``LATENCY_CASES``). ``board="nucleo"`` measures the frame time
    and rate on the board twin (the real NUCLEO image, sim/twin) and leaves the latency out."""
    frame_s = EmulatorConfig(seed=seed).sensor_timing().frame_s
    config = EmulatorConfig(seed=seed, mode="tracking",
                            scene=SceneOptions(name="sun", path="step", amplitude_deg=step_deg))
    if board != "host":
        config = EmulatorConfig(seed=seed, board=board)
    result = ExperimentResult("timing", "Acquisition timing and latency (Table I, eq. 15-16, "
                              "Table II)", config=config.to_query())
    session = _Session(EmulatorConfig(seed=seed, board=board))
    session.run(frames * frame_s)
    rows = np.array(session.frames, dtype=np.float64)
    starts_s, ends_s = rows[:, 1] * 1e-6, rows[:, 2] * 1e-6
    acquisition_ms = float(np.mean(ends_s - starts_s)) * 1000
    fps = 1.0 / float(np.mean(np.diff(starts_s)))
    result.figures += [
        Figure("frame acquisition time", acquisition_ms, "ms", PAPER_FRAME_MS, 0.01,
               "eq. 15: (t1 + t2) * 324 + t3"),
        Figure("frame rate", fps, "fps", PAPER_FPS, 0.01, "eq. 16"),
    ]
    grid = (np.arange(phases) + 0.5) / phases
    per_phase: dict[str, np.ndarray] = {"phase": grid}
    for control, scene in LATENCY_CASES if board == "host" else ():
        runs = [_latency_run(seed, control, scene, float(phase), step_deg) for phase in grid]
        latency = np.array([r[0] for r in runs]) * 1000
        to_step = np.array([r[1] for r in runs]) * 1000
        case = f"{control}, {_SCENE_WORDS[scene]}"
        per_phase[f"latency_ms ({case})"] = latency
        per_phase[f"to_63pct_of_step_ms ({case})"] = to_step
        paper = PAPER_LATENCY_MS if (control, scene) == LATENCY_CASES[0] else None
        result.figures.append(Figure(
            f"end-to-end latency ({case})", float(np.nanmean(latency)), "ms", paper,
            0.05 if paper else None,
            f"event to 63% of its correction, mean of {phases} phases "
            f"({np.nanmin(latency):.0f}-{np.nanmax(latency):.0f})"))
        result.figures.append(Figure(
            f"event to 63% of the step ({case})", float(np.nanmean(to_step)), "ms", None,
            None, "another reading: the target's step instead of the correction"))
        if paper:
            _, _, first, t_jump = runs[0]
            first_flow = next((f for f in first.flows if f.t_us * 1e-6 > t_jump), None)
            flow_ms = (first_flow.t_us * 1e-6 - t_jump) * 1000 if first_flow else math.nan
            result.figures.insert(2, Figure(
                "flow available after the event", flow_ms, "ms", None, None,
                f"event {grid[0] * frame_s * 1000:.1f} ms into a frame: that frame's end; the "
                "sums are built during readout, so PROCESSING adds nothing"))
            att = first.attitude_arrays()
            t, yaw = att["t_s"], att["yaw_deg"]
            base = float(yaw[(t < t_jump) & (t > t_jump - 0.2)].mean())
            window = (t > t_jump - 0.3) & (t < t_jump + 1.5)
            result.series["latency"] = Series({
                "t_from_event_s": t[window] - t_jump, "yaw_deg": yaw[window] - base,
                "target_deg": np.where(t[window] >= t_jump, step_deg, 0.0),
            })
    result.series["frames"] = Series({
        "frame_id": rows[:, 0], "t_start_s": starts_s, "t_end_s": ends_s,
    })
    result.series["phases"] = Series(per_phase)
    return result


# ---------------------------------------------------------------------- track

SWEEP_DPS = (5, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 120)
QUICK_SWEEP_DPS = (10, 30, 60)
SWEEP_MOVING_S = 4.0
"""How long a constant-speed target moves (less when that would pass +-150 deg)."""
SWEEP_MAX_HALF_DEG = 150.0
SETTLE_S = 1.0
"""A constant-speed target counts from this long after it starts (the issue's first second)."""
WALK_EXTENT_DEG = 60.0
"""The straight walks cross from 60 deg left to 60 deg right (or stop and come back)."""
WALKER_SCENES = (("wall", "walker", "cross"), ("room", "room", "cross"),
                 ("turn", "walker", "turn"), ("crossing", "crossing", "cross"))
"""(name in the table, scene, path) of the 1.4 m/s walks at 1.5 m."""


@dataclass(frozen=True)
class WorldWalk:
    """A walk that looks like the world: where, how far, how fast, in front of what."""

    name: str
    scene: str
    path: str
    photo: str | None = None
    distance_m: float = 1.5
    walk_mps: float = 1.4


WORLD_WALKS = (
    WorldWalk("wall 1.0 m", "walker", "cross", distance_m=1.0),
    WorldWalk("wall 2.0 m/s", "walker", "cross", walk_mps=2.0),
    WorldWalk("room 3.0 m 1.0 m/s", "room", "cross", distance_m=3.0, walk_mps=1.0),
    WorldWalk("room 2.0 m 1.8 m/s", "room", "cross", distance_m=2.0, walk_mps=1.8),
    WorldWalk("room 1.0 m", "room", "cross", distance_m=1.0),
    WorldWalk("room turn", "room", "turn"),
)
"""Walks of the default profile besides the four scenes: near, far, brisk, slow, in the
textured room; the walkers in front of each photograph are added by ``world_walks``."""


def world_walks() -> tuple[WorldWalk, ...]:
    """``WORLD_WALKS`` plus, for each photograph installed (``photos.available_photos``), the
    1.4 m/s walker at 1.5 m in front of it, and the walker who stops and turns back and the
    crossing pair in front of the first."""
    photos = available_photos()
    walks = tuple(WorldWalk(f"photo {name}", "walker", "cross", photo=name) for name in photos)
    if photos:
        walks += (WorldWalk(f"photo {photos[0]} turn", "walker", "turn", photo=photos[0]),
                  WorldWalk(f"photo {photos[0]} crossing", "crossing", "cross",
                            photo=photos[0]))
    return walks + WORLD_WALKS
TRACK_START_S = 3.0


@dataclass(frozen=True)
class TrackRun:
    """One tracking run: where, with which law and flow, how fast, and how well."""

    scene: str
    control: str
    method: str
    speed_deg_s: float
    max_error_deg: float
    rms_error_deg: float
    tracked: bool
    max_pitch_deg: float
    series: dict[str, np.ndarray]


def _set_profile(session: _Session, control: str, method: str) -> None:
    """The tracking law and how it measures the target (``CONTROLS``, ``METHODS``)."""
    flow_method, target = METHODS[method]
    session.command(m.SetParam(m.ParamId.TRACK_CONTROL, CONTROLS[control]))
    session.command(m.SetParam(m.ParamId.FLOW_METHOD, flow_method))
    session.command(m.SetParam(m.ParamId.TRACK_TARGET, target))


def track_run(seed: int, *, scene: str, path: str, control: str, method: str,
              speed_dps: float = 10.0, amplitude_deg: float = WALK_EXTENT_DEG,
              settle_s: float = 0.0, label: str | None = None, photo: str | None = None,
              distance_m: float = 1.5, walk_mps: float = 1.4) -> TrackRun:
    """Track one target: reference at 0.6 s, tracking from 1.2 s, the target moves from
    ``TRACK_START_S``. The error is the platform's heading (IMU yaw) minus the target's
    azimuth (ground truth), from ``settle_s`` after the start to the end of the motion;
    tracked while it stays within ``TRACKED_ERROR_PX`` pixels."""
    config = EmulatorConfig(seed=seed, scene=SceneOptions(
        name=scene, path=path, target_speed_dps=speed_dps, amplitude_deg=amplitude_deg,
        start_s=TRACK_START_S, photo=photo, distance_m=distance_m, walk_mps=walk_mps))
    session = _Session(config)
    _set_profile(session, control, method)
    session.run(0.6)
    session.command(m.SetReference())
    session.run(0.6)
    session.command(m.SetTracking(True))
    target = session.emu.scene.target
    assert target is not None
    trajectory = target.trajectory
    end_s = TRACK_START_S + trajectory.moving_s
    session.run(end_s + 0.3 - session.emu.t_s, dt_s=0.1)
    att = session.attitude_arrays()
    t = att["t_s"]
    az, el = session.emu.scene.target_direction(t)
    error = (att["yaw_deg"] - az + 180.0) % 360.0 - 180.0
    window = (t >= TRACK_START_S + settle_s) & (t <= end_s)
    worst = float(np.abs(error[window]).max())
    rms = float(np.sqrt(np.mean(error[window] ** 2)))
    if path in ("cross", "turn"):
        speed = math.degrees(trajectory.walk_mps / trajectory.distance_m)
    else:
        speed = speed_dps
    shown = (t >= TRACK_START_S - 0.5) & (t <= end_s + 0.3)
    pitch = float(np.abs(att["pitch_deg"] - el)[window].max())
    series = {"t_s": t[shown] - TRACK_START_S, "target_deg": az[shown],
              "yaw_deg": att["yaw_deg"][shown], "error_deg": error[shown]}
    return TrackRun(label or scene, control, method, speed, worst, rms,
                    worst <= tracked_error_limit_deg(config), pitch, series)


def sweep_amplitude_deg(speed_dps: float) -> float:
    """Half the travel of a constant-speed target: ``SWEEP_MOVING_S`` of motion, at most
    +-``SWEEP_MAX_HALF_DEG`` (the platform starts facing it, at minus this)."""
    return min(SWEEP_MAX_HALF_DEG, speed_dps * SWEEP_MOVING_S / 2)


def tracked_step(seed: int, control: str, method: str = "paper", step_deg: float = 4.0,
                 window_s: float = 3.0) -> dict[str, float | np.ndarray]:
    """A person standing 1.5 m away in front of the plain wall steps ``step_deg`` to the side
    at a frame's start while tracked: overshoot and the time to settle within 5 %."""
    frame_s = EmulatorConfig(seed=seed).sensor_timing().frame_s
    t_jump = 15 * frame_s + 1e-6
    config = EmulatorConfig(seed=seed, mode="tracking", scene=SceneOptions(
        name="walker", path="step", amplitude_deg=step_deg, start_s=t_jump))
    session = _Session(config)
    _set_profile(session, control, method)
    session.run(t_jump + window_s)
    att = session.attitude_arrays()
    t, yaw = att["t_s"] - t_jump, att["yaw_deg"]
    base = float(yaw[(t < 0) & (t > -0.3)].mean())
    response = (yaw - base) / step_deg
    after = t >= 0
    outside = np.nonzero(after & (np.abs(response - 1.0) > 0.05))[0]
    settle = float(t[outside[-1]]) if outside.size else 0.0
    return {"overshoot_pct": max(0.0, float(response[after].max()) - 1.0) * 100,
            "settle_ms": settle * 1000, "t_s": t[t >= -0.3], "response": response[t >= -0.3]}


def _walk_speed_dps(walk: WorldWalk) -> float:
    """The walk's peak angular speed: walking speed over the closest distance."""
    return math.degrees(walk.walk_mps / walk.distance_m)


def run_track(seed: int = 1, speeds_dps: Sequence[float] | None = None,
              quick: bool = False) -> ExperimentResult:
    """Each tracking law with each way of measuring the target: constant angular speeds
    (walkers circling at 1.5 m, from standing) and the 1.4 m/s walks at 1.5 m in each scene;
    then the default profile (and the window's flow beside it) on the walks that look like the
    world (``world_walks``); one row per run in ``track_summary.csv``; the fastest constant
    speed tracked; the tracked 4 deg step."""
    if speeds_dps is None:
        speeds_dps = QUICK_SWEEP_DPS if quick else SWEEP_DPS
    scenes = WALKER_SCENES[:1] if quick else WALKER_SCENES
    config = EmulatorConfig(seed=seed, scene=SceneOptions(name="walker"))
    result = ExperimentResult("track", "Tracking people and constant-speed targets",
                              config=config.to_query())
    limit_deg = tracked_error_limit_deg(config)
    runs: list[TrackRun] = []
    sweep: dict[str, list[float]] = {"speed_dps": [float(v) for v in speeds_dps]}
    fastest_of: dict[str, float] = {}
    for control, method in PROFILES:
        combo = f"{control} law, {METHOD_WORDS[method]}"
        worst_errors = []
        fastest = 0.0
        for speed in speeds_dps:
            run = track_run(seed, scene="walker", path="sweep", control=control,
                            method=method, speed_dps=float(speed),
                            amplitude_deg=sweep_amplitude_deg(float(speed)),
                            settle_s=SETTLE_S, label="constant")
            runs.append(run)
            worst_errors.append(run.max_error_deg)
            if run.tracked:
                fastest = max(fastest, float(speed))
        sweep[f"max_error_deg ({combo})"] = worst_errors
        fastest_of[control] = max(fastest_of.get(control, 0.0), fastest)
        result.figures.append(Figure(
            f"fastest tracked, {combo}", fastest, "deg/s", None, None,
            f"constant speed from standing; error <= {TRACKED_ERROR_PX:g} px "
            f"({limit_deg:.1f} deg) after the first second"))
        for name, scene, path in scenes:
            run = track_run(seed, scene=scene, path=path, control=control, method=method,
                            label=name)
            runs.append(run)
            if name == "wall" or method != "refined":
                result.figures.append(_walk_figure(f"{name} walk RMS error, {combo}", run,
                                                   "1.4 m/s at 1.5 m"))
            if name == "wall" and (control, method) in (("paper", "paper"), DEFAULT_PROFILE):
                result.series[f"error_{control}_{method}"] = Series(run.series)
    walks = () if quick else world_walks()
    for control, method in (("predictive", "paper"), DEFAULT_PROFILE):
        for walk in walks:
            run = track_run(seed, scene=walk.scene, path=walk.path, control=control,
                            method=method, label=walk.name, photo=walk.photo,
                            distance_m=walk.distance_m, walk_mps=walk.walk_mps)
            runs.append(run)
            result.figures.append(_walk_figure(
                f"{walk.name} walk RMS error, {control} law, {METHOD_WORDS[method]}", run,
                f"{walk.walk_mps:g} m/s at {walk.distance_m:g} m (peak "
                f"{_walk_speed_dps(walk):.0f} deg/s)"))
    for control, method in (("paper", "paper"), ("predictive", "paper"), DEFAULT_PROFILE):
        step = tracked_step(seed, control, method)
        combo = f"{control} law, {METHOD_WORDS[method]}"
        result.figures.append(Figure(f"tracked 4 deg step overshoot, {combo}", float(
            step["overshoot_pct"]), "%", None, None, "a person stepping aside"))
        result.figures.append(Figure(f"tracked 4 deg step settling, {combo}", float(
            step["settle_ms"]), "ms", None, None, "to within 5 % for good"))
        result.series[f"step_{control}_{method}"] = Series({
            "t_s": np.asarray(step["t_s"]), "response": np.asarray(step["response"])})
    result.series["sweep"] = Series({k: np.array(v) for k, v in sweep.items()})
    result.runs = Series({
        "scene": np.array([r.scene for r in runs]),
        "control": np.array([r.control for r in runs]),
        "method": np.array([r.method for r in runs]),
        "speed_deg_s": np.array([r.speed_deg_s for r in runs]),
        "max_error_deg": np.array([r.max_error_deg for r in runs]),
        "rms_error_deg": np.array([r.rms_error_deg for r in runs]),
        "tracked": np.array([r.tracked for r in runs]),
        "max_pitch_deg": np.array([r.max_pitch_deg for r in runs]),
    })
    result.footer.append("fastest tracked: " + ", ".join(
        f"{fastest_of[c]:g} deg/s ({c})" for c in CONTROLS))
    missing = sorted(set(PHOTOS) - set(available_photos()))
    if missing and not quick:
        result.footer.append("photographs left out (scikit-image is not installed): "
                             + ", ".join(missing))
    return result


def _walk_figure(name: str, run: TrackRun, what: str) -> Figure:
    """A walk's RMS error, with its largest error and whether it stayed within 2 px."""
    verdict = "tracked" if run.tracked else "lost"
    return Figure(name, run.rms_error_deg, "deg", None, None,
                  f"{what}, start to finish; max {run.max_error_deg:.1f} deg, {verdict}")


RUNNERS: dict[str, Callable[..., ExperimentResult]] = {
    "step": run_step,
    "rhombus": run_rhombus,
    "timing": run_timing,
    "track": run_track,
}


def run(name: str, seed: int = 1, quick: bool = False, board: str = "host") -> ExperimentResult:
    """Run experiment ``name`` (one of ``NAMES``); ``quick`` shortens it for smoke tests;
    ``board="nucleo"`` runs the frame timing on the board twin (timing only)."""
    if name not in RUNNERS:
        raise ValueError(f"unknown experiment {name!r} (known: {', '.join(NAMES)})")
    if board != "host" and name != "timing":
        raise ValueError(f"experiment {name} runs on the host build only; "
                         "board=nucleo measures the timing experiment")
    if name == "timing" and board != "host":
        return run_timing(seed, frames=14 if quick else 30, board=board)
    if name == "track":
        return run_track(seed, quick=quick)
    if name == "timing":
        return run_timing(seed, frames=14 if quick else 30, phases=4 if quick else LATENCY_PHASES)
    if name == "rhombus":
        return run_rhombus(seed, period_s=6.0 if quick else 12.0)
    return run_step(seed, window_s=1.0 if quick else 1.5)
