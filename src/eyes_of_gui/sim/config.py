"""The emulator's options: one table shared by the ``emulator://`` URL and the CLI.

``emulator://?seed=1&timing=paper&scene=walker`` and ``eyes-of-emulator --seed 1 --timing
paper --scene walker`` mean the same thing; ``OPTIONS`` lists every key with its parser and
meaning (``docs/emulator.md`` has the same table). Unknown keys and bad values raise
``ValueError`` naming the key and what it accepts. The choices a host offers (``SCENES``,
``TIMINGS``), their defaults and ``emulator_url`` are here too, so the app and the CLI build
the same URLs. Pure values, any thread.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qsl, urlencode, urlsplit

from eyes_of_gui.protocol.transports import DEFAULT_BAUDRATE
from eyes_of_gui.sim.photos import PHOTOS, photo_name
from eyes_of_gui.sim.scene import DEFAULT_SCENE, SCENES, SceneOptions
from eyes_of_gui.sim.targets import PATHS
from eyes_of_gui.sim.timing import (
    ADNS2610_SIZE,
    FAST_DEFAULT_FPS,
    SensorTiming,
    fast_timing,
    paper_timing,
)

SCHEME = "emulator"
TIMINGS = ("paper", "fast")
DEFAULT_TIMING = "paper"
DEFAULT_SEED = 1
POWER_ON_MODES = ("idle", "streaming", "flow", "tracking")
DEFAULT_BAUD = DEFAULT_BAUDRATE
"""The emulated UART runs at the rate a host opens ports at by default."""


def emulator_url(scene: str = DEFAULT_SCENE, timing: str = DEFAULT_TIMING,
                 seed: int = DEFAULT_SEED) -> str:
    """``emulator://?seed=1&timing=paper&scene=lab``: an emulated platform looking at ``scene``
    with the ``timing`` profile. The values are not checked here; opening the URL does."""
    return f"{SCHEME}://?{urlencode({'seed': seed, 'timing': timing, 'scene': scene})}"


SENSOR_SIDES: dict[str, tuple[int, ...]] = {"left": (0,), "right": (1,), "both": (0, 1)}
"""``dead_sensor`` values and the sensor indexes (0 left, 1 right) each names."""


@dataclass(frozen=True)
class FaultConfig:
    """What goes wrong on the wire (all off by default)."""

    corrupt: float = 0.0
    """Probability that any one device -> host byte has a bit flipped."""
    drop: float = 0.0
    """Probability that a whole device -> host frame is lost."""
    garbage: float = 0.0
    """Probability that a burst of 1-64 random bytes (line noise, a stray debug print) comes
    before a device -> host frame."""
    stall_s: float = 0.0
    """Length of a periodic stall during which the device sends nothing (bytes wait)."""
    stall_every_s: float = 5.0
    unplug_after_s: float | None = None
    """Seconds after opening when the cable is pulled: reads and writes raise SerialException."""
    replug_after_s: float | None = None
    """Seconds after the unplug when the same device can be opened again (powered on afresh)."""
    dead_sensor: str | None = None
    """``left``, ``right`` or ``both``: that image sensor stops answering (its frames read all
    zeros with TIMEOUT, its flow is invalid, STATUS reports SENSOR_LEFT/RIGHT)."""
    dead_after_s: float = 0.0
    """Seconds after opening when ``dead_sensor`` dies (0: dead from the start)."""

    @property
    def any(self) -> bool:
        return bool(self.corrupt or self.drop or self.garbage or self.stall_s
                    or self.unplug_after_s is not None or self.dead_sensor is not None)

    @property
    def dead_sides(self) -> tuple[int, ...]:
        """Sensor indexes (0 left, 1 right) that ``dead_sensor`` names."""
        return SENSOR_SIDES.get(self.dead_sensor or "", ())


PROTOCOL_VERSIONS = ("1.1", "1.0")
BOARDS = ("host", "nucleo")
"""``board``: the C core on the host port (the emulator's device) or the NUCLEO twin, which runs
the real NUCLEO-L476RG image on an emulated STM32L476 (sim/twin)."""


@dataclass(frozen=True)
class EmulatorConfig:
    """Everything that makes one emulated platform; ``from_query`` parses the URL form."""

    seed: int = DEFAULT_SEED
    timing: str = DEFAULT_TIMING
    fps: float = FAST_DEFAULT_FPS
    width: int = ADNS2610_SIZE
    height: int = ADNS2610_SIZE
    scene: SceneOptions = field(default_factory=SceneOptions)
    mode: str = "streaming"
    baud: int = DEFAULT_BAUD
    faults: FaultConfig = field(default_factory=FaultConfig)
    speed: float = 1.0
    """Pacing of a real-time host (URL handler, pty, TCP): device seconds per wall second;
    ``math.inf`` ("max") runs as fast as the host reads."""
    protocol: str = "1.1"
    """The protocol version the firmware answers as: "1.1", or "1.0" as an older board."""
    flash: str | None = None
    """File that keeps the parameter flash across runs (None: in memory)."""
    board: str = "host"
    """"host": the C core built for the host; "nucleo": the board twin running the NUCLEO
    image."""

    @property
    def protocol_minor(self) -> int:
        return int(self.protocol.split(".")[1])

    def __post_init__(self) -> None:
        if self.timing not in TIMINGS:
            raise ValueError(f"timing must be one of {', '.join(TIMINGS)}, got {self.timing!r}")
        if self.mode not in POWER_ON_MODES:
            raise ValueError(f"mode must be one of {', '.join(POWER_ON_MODES)}, got {self.mode!r}")
        if self.timing == "paper" and (self.width, self.height) != (ADNS2610_SIZE,) * 2:
            raise ValueError(f"timing=paper is the {ADNS2610_SIZE}x{ADNS2610_SIZE} ADNS-2610; "
                             "use timing=fast for other sizes")
        if self.board == "nucleo" and self.timing != "paper":
            raise ValueError("board=nucleo runs the NUCLEO image, whose readout is the paper's: "
                             "leave timing at paper")
        self.sensor_timing()

    def sensor_timing(self) -> SensorTiming:
        if self.timing == "paper":
            return paper_timing()
        return fast_timing(self.fps, self.width, self.height)

    @classmethod
    def from_url(cls, url: str) -> EmulatorConfig:
        """Parse ``emulator://?key=value&...`` (the host part, if any, is ignored)."""
        parts = urlsplit(url)
        if parts.scheme.lower() != SCHEME:
            raise ValueError(f"not an emulator:// URL: {url!r}")
        return cls.from_query(parts.query)

    @classmethod
    def from_query(cls, query: str) -> EmulatorConfig:
        """Parse ``key=value&...``; every key at most once."""
        pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=False)
        seen: set[str] = set()
        values: dict[str, str] = {}
        for key, value in pairs:
            if key in seen:
                raise ValueError(f"emulator option {key!r} given twice")
            seen.add(key)
            values[key] = value
        return cls.from_options(values)

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> EmulatorConfig:
        """Build from option names of ``OPTIONS`` to raw (string or typed) values."""
        by_name = {o.name: o for o in OPTIONS}
        unknown = sorted(set(options) - set(by_name))
        if unknown:
            raise ValueError(
                f"unknown emulator option {unknown[0]!r} (known: {', '.join(sorted(by_name))})"
            )
        top: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {"scene": {}, "faults": {}}
        for name, raw in options.items():
            option = by_name[name]
            value = option.convert(raw)
            if len(option.path) == 1:
                top[option.path[0]] = value
            else:
                nested[option.path[0]][option.path[1]] = value
        try:
            return cls(scene=SceneOptions(**nested["scene"]),
                       faults=FaultConfig(**nested["faults"]), **top)
        except ValueError as exc:
            raise ValueError(f"emulator options: {exc}") from None

    def to_query(self) -> str:
        """The URL query that rebuilds this configuration (only non-default options)."""
        default = EmulatorConfig()
        parts = []
        for option in OPTIONS:
            value = option.read(self)
            if value != option.read(default):
                parts.append(f"{option.name}={option.format(value)}")
        return "&".join(parts)


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ValueError("must be an integer") from None


def _positive_int(text: str) -> int:
    value = _int(text)
    if value < 0:
        raise ValueError("must not be negative")
    return value


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError("must be a number") from None


def _probability(text: str) -> float:
    value = _float(text)
    if not 0.0 <= value <= 1.0:
        raise ValueError("must be between 0 and 1")
    return value


def _non_negative(text: str) -> float:
    value = _float(text)
    if not value >= 0.0 or math.isinf(value):
        raise ValueError("must be a finite number >= 0")
    return value


def _positive(text: str) -> float:
    value = _float(text)
    if not value > 0.0 or math.isinf(value):
        raise ValueError("must be a finite number > 0")
    return value


def _speed(text: str) -> float:
    if str(text).lower() in ("max", "inf"):
        return math.inf
    return _positive(text)


def _choice(choices: tuple[str, ...]) -> Callable[[str], str]:
    def convert(text: str) -> str:
        if text not in choices:
            raise ValueError(f"must be one of {', '.join(choices)}")
        return text
    return convert


@dataclass(frozen=True)
class Option:
    """One option: its name (URL key, and ``--name`` on the CLI), parser, place and help."""

    name: str
    parse: Callable[[str], Any]
    path: tuple[str, ...]
    help: str
    metavar: str = "X"

    def convert(self, raw: Any) -> Any:
        try:
            return self.parse(str(raw))
        except ValueError as exc:
            raise ValueError(f"emulator option {self.name}={raw!r}: {exc}") from None

    def read(self, config: EmulatorConfig) -> Any:
        value: Any = config
        for attr in self.path:
            value = getattr(value, attr)
        return value

    def format(self, value: Any) -> str:
        if value is None:
            return ""
        if isinstance(value, float):
            if math.isinf(value):
                return "max"
            short = format(value, ".12g")
            return short if float(short) == value else repr(value)
        return str(value)


def _optional(parse: Callable[[str], Any]) -> Callable[[str], Any]:
    def convert(text: str) -> Any:
        return None if text in ("", "none") else parse(text)
    return convert


OPTIONS: tuple[Option, ...] = (
    Option("seed", _int, ("seed",), "seed of every random process (same seed, same bytes)", "N"),
    Option("timing", _choice(TIMINGS), ("timing",),
           "sensor readout: paper (Table I: 211.3 ms, 4.73 fps) or fast", "paper|fast"),
    Option("fps", _positive, ("fps",), "frame rate of the fast profile", "FPS"),
    Option("width", _positive_int, ("width",), "pixels per row (fast profile)", "PX"),
    Option("height", _positive_int, ("height",), "pixel rows (fast profile)", "PX"),
    Option("scene", _choice(SCENES), ("scene", "name"),
           "what the cameras see: " + ", ".join(SCENES), "NAME"),
    Option("path", _optional(_choice(PATHS)), ("scene", "path"),
           "target trajectory: " + ", ".join(PATHS) + " (default: the scene's own)", "PATH"),
    Option("distance", _positive, ("scene", "distance_m"), "walker distance in metres", "M"),
    Option("target_speed", _non_negative, ("scene", "target_speed_dps"),
           "target angular speed on walk paths, deg/s", "DPS"),
    Option("amplitude", _non_negative, ("scene", "amplitude_deg"),
           "half-extent of the target's path, deg", "DEG"),
    Option("walk_speed", _positive, ("scene", "walk_mps"),
           "walking speed on the straight cross and turn paths, m/s", "MPS"),
    Option("period", _positive, ("scene", "period_s"), "period of sinusoid/rhombus paths, s", "S"),
    Option("start", _non_negative, ("scene", "start_s"), "when the target starts moving, s", "S"),
    Option("panorama", _optional(str), ("scene", "panorama_file"),
           "equirectangular image (PNG, JPEG, PGM...), width = 2 x height, instead of the "
           "procedural panorama",
           "FILE"),
    Option("photo", _optional(photo_name), ("scene", "photo"),
           "a real photograph around the platform instead of the procedural panorama: "
           + ", ".join(PHOTOS) + " (all but hopper need scikit-image), or an image file",
           "NAME|FILE"),
    Option("mode", _choice(POWER_ON_MODES), ("mode",),
           "what the firmware does at power-on: " + ", ".join(POWER_ON_MODES), "MODE"),
    Option("baud", _positive_int, ("baud",), "UART speed of the device, bit/s", "BAUD"),
    Option("corrupt", _probability, ("faults", "corrupt"),
           "probability of a bit error in each device -> host byte", "P"),
    Option("drop", _probability, ("faults", "drop"),
           "probability that a device -> host frame is lost", "P"),
    Option("garbage", _probability, ("faults", "garbage"),
           "probability of a burst of random bytes before a device -> host frame", "P"),
    Option("stall", _non_negative, ("faults", "stall_s"),
           "seconds of silence every stall_every seconds", "S"),
    Option("stall_every", _positive, ("faults", "stall_every_s"), "period of the stalls, s", "S"),
    Option("unplug_after", _optional(_non_negative), ("faults", "unplug_after_s"),
           "pull the cable this many seconds after opening", "S"),
    Option("replug_after", _optional(_non_negative), ("faults", "replug_after_s"),
           "the device can be opened again this many seconds after the unplug", "S"),
    Option("dead_sensor", _optional(_choice(tuple(SENSOR_SIDES))), ("faults", "dead_sensor"),
           "image sensor that stops answering: left, right or both", "SIDE"),
    Option("dead_after", _non_negative, ("faults", "dead_after_s"),
           "device seconds after opening when dead_sensor dies", "S"),
    Option("protocol", _choice(PROTOCOL_VERSIONS), ("protocol",),
           "protocol version the device answers as: 1.1, or 1.0 like an older board", "1.1|1.0"),
    Option("flash", _optional(str), ("flash",),
           "file that keeps what PARAM_STORAGE STORE writes across runs (default: in memory)",
           "FILE"),
    Option("board", _choice(BOARDS), ("board",),
           "host (the C core on the host, the emulator's device) or nucleo: the real "
           "NUCLEO-L476RG image on an emulated STM32L476 with its sensors and gimbal (needs the "
           "ARM tools)", "host|nucleo"),
    Option("speed", _speed, ("speed",),
           "device seconds per wall-clock second for real-time hosts; max: as fast as read",
           "X|max"),
)
