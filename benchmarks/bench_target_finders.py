"""Three ways to tell a moving target from a textured background, side by side, on the same frames.

The frames come from the default profile tracking a 1.4 m/s walker at 1.5 m (the platform
turning, as it does while it tracks) in front of the plain wall, the textured room and real
photographs, and from the empty room while the platform sweeps (where any fix is a false one).
Each way gets both sensors' frames, the previous ones and the attitude when each row was read,
and says where the target is (a yaw bearing at the middle of the two exposures) or that
nothing moves:

- ``region``: the device's own (firmware/core/src/target.c, called through the host library):
  the previous frame derotated by the ego-motion, the centroid of what differs beyond noise
  plus an eighth of the local gradient;
- ``blocks``: optical flow per 6x6 block (the paper's one-step least squares) between the
  derotated previous frame and this one; blocks whose flow exceeds 0.25 px are the target,
  weighted by their flow times their gradient energy;
- ``two-motion``: a robust fit of one motion to the whole window (iteratively reweighted least
  squares on the brightness-constancy residuals, Tukey weights): the background; the pixels it
  leaves out are fitted again as a second motion, and their centroid is the target.

Reports, per scene: the share of moving frames with a fix, the fixes' error against the ground
truth (RMS, largest) and false fixes per frame on the empty room. Prototypes of the two others
are numpy here, for the measurement only.

    python3 dev.py bench bench_target_finders [--seeds 1,2,3]
"""

from __future__ import annotations

import argparse
import ctypes
import itertools
import math
from dataclasses import dataclass

import numpy as np

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.device import library
from eyes_of_gui.sim.experiments import TRACK_START_S, WALK_EXTENT_DEG, _Session, _set_profile
from eyes_of_gui.sim.photos import available_photos
from eyes_of_gui.sim.scene import SceneOptions

PIXEL_DEG = 100.0 / 18
TOE_DEG = 4.0
MAX_SIDE = 64  # the host library's EYES_MAX_WIDTH and EYES_MAX_HEIGHT


@dataclass
class Frame:
    t_mid_s: float
    yaw_deg: float
    pitch_deg: float
    row_yaw_deg: np.ndarray
    row_pitch_deg: np.ndarray
    pixels: tuple[np.ndarray, np.ndarray]
    truth_deg: float | None


class _Recorder(_Session):
    def __init__(self, config: EmulatorConfig) -> None:
        super().__init__(config)
        self.stereo: list[m.StereoFrame] = []

    def drain(self) -> None:
        for decoded in self.decoder.feed(self.emu.read()):
            message = decoded.message
            if isinstance(message, m.Attitude):
                self.attitude.append(message)
            elif isinstance(message, m.StereoFrame):
                self.stereo.append(message)


def record(seed: int, scene: str, path: str | None, photo: str | None,
           duration_s: float) -> list[Frame]:
    """Frames of a tracking run of the default profile (or of the empty room while a rhombus
    moves the platform), with each row's attitude interpolated from the 10 ms ATTITUDE stream."""
    config = EmulatorConfig(seed=seed, scene=SceneOptions(
        name=scene, path=path, start_s=TRACK_START_S, amplitude_deg=WALK_EXTENT_DEG,
        photo=photo))
    session = _Recorder(config)
    timing = config.sensor_timing()
    _set_profile(session, "predictive", "region")
    session.run(0.6)
    session.command(m.SetReference())
    session.run(0.6)
    if scene == "lab":
        session.command(m.Move(int(m.Direction.E), 1500))
        session.run(1.0)
        session.command(m.Move(int(m.Direction.W), 3000))
    else:
        session.command(m.SetTracking(True))
    session.run(duration_s, dt_s=0.1)
    att = session.attitude_arrays()
    target = session.emu.scene.target
    frames = []
    period_ns = timing.t1_ns + timing.t2_ns
    for message in session.stereo:
        start_ns = message.t_start_us * 1000
        rows_ns = start_ns + timing.t3_ns + timing.t1_ns + np.arange(timing.height) * (
            timing.width * period_ns)
        rows_s = rows_ns * 1e-9
        mid_s = (start_ns + timing.t3_ns + timing.t1_ns
                 + timing.pixel_count // 2 * period_ns) * 1e-9
        if mid_s > att["t_s"][-1]:
            break
        truth = None
        if target is not None:
            truth = float(session.emu.scene.target_direction(np.array([mid_s]))[0][0])
        frames.append(Frame(
            mid_s, float(np.interp(mid_s, att["t_s"], att["yaw_deg"])),
            float(np.interp(mid_s, att["t_s"], att["pitch_deg"])),
            np.interp(rows_s, att["t_s"], att["yaw_deg"]),
            np.interp(rows_s, att["t_s"], att["pitch_deg"]),
            (message.left.pixels.astype(np.float64), message.right.pixels.astype(np.float64)),
            truth))
    return frames


# ---------------------------------------------------------------------- the device's own


class _Rows(ctypes.Structure):
    _fields_ = [("ok", ctypes.c_uint8), ("yaw_cdeg", ctypes.c_int32 * MAX_SIDE),
                ("pitch_cdeg", ctypes.c_int32 * MAX_SIDE)]


class _Shot(ctypes.Structure):
    _fields_ = [("valid", ctypes.c_uint8),
                ("pixels", (ctypes.c_uint8 * (MAX_SIDE * MAX_SIDE)) * 2),
                ("pixels_ok", ctypes.c_uint8 * 2), ("t_us", ctypes.c_int64),
                ("yaw_cdeg", ctypes.c_int64), ("pitch_cdeg", ctypes.c_int64), ("rows", _Rows)]


class _Memory(ctypes.Structure):
    _fields_ = [("previous", _Shot), ("anchor", _Shot)]


class _View(ctypes.Structure):
    _fields_ = [("t_us", ctypes.c_int64), ("yaw_cdeg", ctypes.c_int64),
                ("pitch_cdeg", ctypes.c_int64), ("rows", ctypes.POINTER(_Rows)),
                ("fov_cdeg", ctypes.c_int64), ("width", ctypes.c_uint),
                ("height", ctypes.c_uint), ("gated", ctypes.c_uint8),
                ("gate_yaw_cdeg", ctypes.c_int64)]


class _Fix(ctypes.Structure):
    _fields_ = [("valid", ctypes.c_uint8), ("t_us", ctypes.c_int64), ("yaw_cdeg", ctypes.c_int64),
                ("pitch_cdeg", ctypes.c_int64), ("weight_q8", ctypes.c_int64)]


class DeviceRegion:
    """The C core's finder, ungated and without its anchor (the law's gate and the older frame
    are left out: every finder sees the same two frames)."""

    name = "region"

    def __init__(self) -> None:
        self.lib = library.load()
        self.memory = _Memory()

    def _view(self, frame: Frame) -> tuple[_View, _Rows, ctypes.Array]:
        rows = _Rows(1)
        for r in range(len(frame.row_yaw_deg)):
            rows.yaw_cdeg[r] = round(frame.row_yaw_deg[r] * 100)
            rows.pitch_cdeg[r] = round(frame.row_pitch_deg[r] * 100)
        view = _View(round(frame.t_mid_s * 1e6), round(frame.yaw_deg * 100),
                     round(frame.pitch_deg * 100), ctypes.pointer(rows), 10000, 18, 18, 0, 0)
        buffers = [(ctypes.c_uint8 * 324)(*p.astype(np.uint8).ravel()) for p in frame.pixels]
        pixels = (ctypes.POINTER(ctypes.c_uint8) * 2)(
            *(ctypes.cast(b, ctypes.POINTER(ctypes.c_uint8)) for b in buffers))
        return view, rows, (pixels, buffers)

    def __call__(self, previous: Frame, frame: Frame) -> float | None:
        view, _rows, (pixels, _keep) = self._view(previous)
        self.memory = _Memory()
        # found=1: the anchor is this frame too, so only the previous frame is searched (the
        # others see two frames as well)
        self.lib.eyes_target_remember(ctypes.byref(self.memory), pixels, 324, ctypes.byref(view),
                                      1)
        view, _rows, (pixels, _keep) = self._view(frame)
        fix = _Fix()
        self.lib.eyes_target_find(ctypes.byref(self.memory), pixels, ctypes.byref(view),
                                  ctypes.byref(fix))
        return fix.yaw_cdeg / 100.0 if fix.valid else None


# ---------------------------------------------------------------------- the two others


def _warp(previous: np.ndarray, shift_x: np.ndarray, shift_y: np.ndarray) -> np.ndarray:
    """The previous frame moved by each row's (shift_x, shift_y) px, bilinear; NaN outside."""
    h, w = previous.shape
    out = np.full((h, w), np.nan)
    cols = np.arange(w, dtype=np.float64)
    for r in range(h):
        x = cols - shift_x[r]
        y = r - shift_y[r]
        if not 0 <= y <= h - 1:
            continue
        y0 = min(math.floor(y), h - 2)
        fy = y - y0
        row = previous[y0] * (1 - fy) + previous[y0 + 1] * fy
        inside = (x >= 0) & (x <= w - 1)
        x0 = np.clip(np.floor(x).astype(int), 0, w - 2)
        fx = x - x0
        out[r, inside] = (row[x0] * (1 - fx) + row[x0 + 1] * fx)[inside]
    return out


def _derotated(previous: Frame, frame: Frame, side: int) -> tuple[np.ndarray, np.ndarray]:
    shift_x = -(frame.row_yaw_deg - previous.row_yaw_deg) / PIXEL_DEG
    shift_y = (frame.row_pitch_deg - previous.row_pitch_deg) / PIXEL_DEG
    warped = _warp(previous.pixels[side], shift_x, shift_y)
    current = frame.pixels[side]
    ok = ~np.isnan(warped)
    if ok.sum() > 0:
        warped = warped * (current[ok].sum() / max(warped[ok].sum(), 1e-9))
    return warped, current


def _gradients(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mean = (a + b) / 2
    gx = np.zeros_like(mean)
    gy = np.zeros_like(mean)
    gx[:, 1:-1] = (mean[:, 2:] - mean[:, :-2]) / 2
    gy[1:-1, :] = (mean[2:, :] - mean[:-2, :]) / 2
    return gx, gy, b - a


def _bearing(frame: Frame, side: int, column: float) -> float:
    toe = -TOE_DEG if side == 0 else TOE_DEG
    return frame.yaw_deg + (column - 8.5) * PIXEL_DEG + toe


class Blocks:
    """Flow per 6x6 block against the ego-motion field (zero after derotation)."""

    name = "blocks"
    MIN_FLOW_PX = 0.25
    MIN_WEIGHT = 40.0

    def __call__(self, previous: Frame, frame: Frame) -> float | None:
        total = weighted = 0.0
        for side in (0, 1):
            warped, current = _derotated(previous, frame, side)
            gx, gy, gt = _gradients(warped, current)
            for r0 in range(0, 18, 6):
                for c0 in range(0, 18, 6):
                    sl = (slice(max(r0, 1), min(r0 + 6, 17)), slice(max(c0, 1), min(c0 + 6, 17)))
                    x, y, t = gx[sl].ravel(), gy[sl].ravel(), gt[sl].ravel()
                    ok = ~(np.isnan(x) | np.isnan(y) | np.isnan(t))
                    x, y, t = x[ok], y[ok], t[ok]
                    a = np.array([[x @ x, x @ y], [x @ y, y @ y]])
                    if x.size < 8 or np.linalg.det(a) < 1e-6:
                        continue
                    u, v = np.linalg.solve(a, -np.array([x @ t, y @ t]))
                    speed = math.hypot(u, v)
                    if speed < self.MIN_FLOW_PX:
                        continue
                    weight = speed * float(np.trace(a))
                    total += weight
                    weighted += weight * _bearing(frame, side, c0 + 2.5)
        return weighted / total if total >= self.MIN_WEIGHT else None


class TwoMotion:
    """A robust fit of the dominant motion; the second motion is what it leaves out."""

    name = "two-motion"
    TUKEY_C = 4.0
    MIN_OUTLIERS = 6

    def __call__(self, previous: Frame, frame: Frame) -> float | None:
        total = weighted = 0.0
        for side in (0, 1):
            warped, current = _derotated(previous, frame, side)
            gx, gy, gt = _gradients(warped, current)
            inner = np.zeros_like(gt, dtype=bool)
            inner[1:-1, 1:-1] = True
            ok = inner & ~(np.isnan(gx) | np.isnan(gy) | np.isnan(gt))
            x, y, t = gx[ok], gy[ok], gt[ok]
            cols = np.nonzero(ok)[1].astype(np.float64)
            if t.size < 20:
                continue
            w = np.ones_like(t)
            uv = np.zeros(2)
            for _ in range(5):
                a = np.stack((x, y), axis=1)
                aw = a * w[:, None]
                uv = np.linalg.lstsq(aw.T @ a + 1e-6 * np.eye(2), -(aw.T @ t), rcond=None)[0]
                residual = a @ uv + t
                scale = 1.4826 * np.median(np.abs(residual)) + 0.5
                z = residual / (self.TUKEY_C * scale)
                w = np.where(np.abs(z) < 1, (1 - z * z) ** 2, 0.0)
            outliers = w == 0.0
            if outliers.sum() < self.MIN_OUTLIERS:
                continue
            strength = np.abs(residual[outliers])
            total += strength.sum()
            weighted += (strength * np.array([_bearing(frame, side, c)
                                              for c in cols[outliers]])).sum()
        return weighted / total if total > 0 else None


# ---------------------------------------------------------------------- the comparison


def _wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


def evaluate(finder, frames: list[Frame]) -> tuple[float, float, float, int]:
    """(share of moving frames with a fix, RMS error, largest error, fixes)."""
    errors = []
    moving = 0
    for previous, frame in itertools.pairwise(frames):
        if frame.t_mid_s < TRACK_START_S + 0.2 or frame.truth_deg is None:
            continue
        truth_then = (previous.truth_deg + frame.truth_deg) / 2 if previous.truth_deg else None
        if truth_then is None or abs(frame.truth_deg - previous.truth_deg) < 0.5:
            continue  # standing: nothing to find
        moving += 1
        bearing = finder(previous, frame)
        if bearing is not None:
            errors.append(_wrap(bearing - truth_then))
    e = np.array(errors) if errors else np.array([np.nan])
    return (len(errors) / max(moving, 1), float(np.sqrt(np.nanmean(e * e))),
            float(np.nanmax(np.abs(e))), len(errors))


def false_fixes(finder, frames: list[Frame]) -> float:
    hits = sum(finder(p, f) is not None for p, f in itertools.pairwise(frames))
    return hits / max(len(frames) - 1, 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1,2,3")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    finders = (DeviceRegion(), Blocks(), TwoMotion())
    scenes = [("wall", "walker", None), ("room", "room", None)]
    scenes += [(f"photo {p}", "walker", p) for p in available_photos()]
    print(f"{'scene':18s} " + " ".join(f"{f.name:>30s}" for f in finders))
    print(f"{'':18s} " + " ".join(f"{'found  RMS  max (deg)':>30s}" for _ in finders))
    for label, scene, photo in scenes:
        cells = []
        for finder in finders:
            found, rms, worst, n = [], [], [], 0
            for seed in seeds:
                frames = record(seed, scene, "cross", photo, 5.5)
                share, r, w, k = evaluate(finder, frames)
                found.append(share)
                rms.append(r)
                worst.append(w)
                n += k
            cells.append(f"{np.mean(found) * 100:5.0f} % {np.sqrt(np.nanmean(np.square(rms))):5.2f}"
                         f" {np.nanmax(worst):5.1f} ({n:3d})")
        print(f"{label:18s} " + " ".join(f"{c:>30s}" for c in cells))
    cells = []
    for finder in finders:
        rates = [false_fixes(finder, record(seed, "lab", None, None, 4.0)) for seed in seeds]
        cells.append(f"{np.mean(rates):.2f} false fixes/frame")
    print(f"{'empty room, moving':18s} " + " ".join(f"{c:>30s}" for c in cells))


if __name__ == "__main__":
    main()
