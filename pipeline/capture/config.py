"""The `babble:` section of params.yaml, validated into a frozen dataclass.

Every key must be known and every value of the right type (the generic validator,
pipeline.params.from_dict) and range (here); a wrong one raises a ParamError that names it
(``babble.<key>``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pipeline import params as P
from pipeline.capture.babbling import PATTERNS, SINES
from pipeline.errors import ParamError
from pipeline.layout import JOINTS
from pipeline.simulation.robot import SPEED_LIMIT_DEG_S, START_DEG, urdf_arm_limits_deg

SECTION = "babble"


@dataclass(frozen=True)
class BabbleConfig:
    seed: int = 0
    samples: int = 4000  # stereo samples recorded
    sample_rate: float = 4.0  # Hz: samples (images, joints, touch, ...) per second
    control_rate: float = 40.0  # Hz: velocity command updates per second
    physics_rate: float = 240.0  # Hz: physics steps per second
    cycle_length: float = 2.5  # s: one babbling cycle (one sine of each joint's velocity)
    u_max: float = 13.0  # deg/s: random: a_j ~ U(-u_max, u_max); out_and_back: |a_j| capped at it
    sine: str = "half"  # full: one sine period per cycle; half: one half sine (the real robot's)
    pattern: str = "out_and_back"  # random: the paper's formula; out_and_back: home and out in turn (babbling.py)
    # out_and_back: home per joint, 0 = its low limit, 1 = its high limit
    home: dict = field(default_factory=lambda: {"shoulder_pitch": 1.0, "shoulder_roll": 0.5,
                                                "shoulder_yaw": 0.5, "elbow": 1.0})
    reach: tuple = (0.55, 1.0)  # out_and_back: an outward cycle's share of the way from home to the box's end
    # babbling range per joint, deg (inside the model's limits): commands are clipped to it
    joint_limits: dict = field(default_factory=lambda: {
        "shoulder_pitch": (-45.0, -25.0), "shoulder_roll": (25.0, 45.0),
        "shoulder_yaw": (-10.0, 10.0), "elbow": (40.0, 60.0)})
    eye_tilt: float = 25.0  # deg down from the head's gaze
    eye_version: float = 15.0  # deg to the robot's right
    near_plane: float = 0.05  # m: past the head shell
    far_plane: float = 3.0  # m
    keyboard_position: tuple = (-0.33, 0.32, 0.027)  # m, world: centre of the key tops
    # the fingertip contact: [x, y, z, radius] (m, hand link frame), a sphere added to the hand's
    # collision shape (the same rigid link; the eyes see the same hand); None: the mesh alone
    fingertip: tuple | None = None
    touch_threshold: float = 0.01  # on the mean taxel activation (0-1)
    image_format: str = "png"  # png (lossless) or jpeg
    jpeg_quality: int = 90
    parallel_render: bool = False  # render each eye in a worker process of its own (see the benchmark)

    @property
    def steps_per_control(self) -> int:
        return round(self.physics_rate / self.control_rate)

    @property
    def controls_per_sample(self) -> int:
        return round(self.control_rate / self.sample_rate)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["joint_limits"] = {j: list(self.joint_limits[j]) for j in JOINTS}
        d["keyboard_position"] = list(self.keyboard_position)
        d["fingertip"] = None if self.fingertip is None else list(self.fingertip)
        d["home"] = {j: self.home[j] for j in JOINTS}
        d["reach"] = list(self.reach)
        return d


def _number(key: str, value, *, positive=False, integer=False, lo=None, hi=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise ParamError(f"{SECTION}.{key}", f"expected {'an integer' if integer else 'a number'}, got {value!r}")
    if not math.isfinite(value):
        raise ParamError(f"{SECTION}.{key}", f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise ParamError(f"{SECTION}.{key}", f"must be positive, got {value!r}")
    if lo is not None and value < lo:
        raise ParamError(f"{SECTION}.{key}", f"must be at least {lo}, got {value!r}")
    if hi is not None and value > hi:
        raise ParamError(f"{SECTION}.{key}", f"must be at most {hi}, got {value!r}")
    return value if integer else float(value)


def _multiple(key: str, fast: float, slow: float, slow_key: str) -> None:
    ratio = fast / slow
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ParamError(f"{SECTION}.{key}", f"must be a whole multiple of {slow_key} ({slow}), got {fast}")


def from_dict(raw) -> BabbleConfig:
    """The section validated: its keys and types by the generic validator, then the ranges."""
    d = dataclasses.asdict(P.from_dict(BabbleConfig, raw, SECTION))
    out = _numbers(d)
    out.update(_choices(d))
    out.update(_shape(d))
    out["joint_limits"] = _joint_limits(d["joint_limits"])
    return BabbleConfig(**out)


def _numbers(d: dict) -> dict:
    """The scalar settings in range, and consistent with each other."""
    out = {
        "seed": _number("seed", d["seed"], integer=True, lo=0),
        "samples": _number("samples", d["samples"], integer=True, lo=1),
        "sample_rate": _number("sample_rate", d["sample_rate"], positive=True),
        "control_rate": _number("control_rate", d["control_rate"], positive=True),
        "physics_rate": _number("physics_rate", d["physics_rate"], positive=True, lo=60.0),
        "cycle_length": _number("cycle_length", d["cycle_length"], positive=True),
        "u_max": _number("u_max", d["u_max"], positive=True),
        "eye_tilt": _number("eye_tilt", d["eye_tilt"], lo=-60.0, hi=60.0),
        "eye_version": _number("eye_version", d["eye_version"], lo=-60.0, hi=60.0),
        "near_plane": _number("near_plane", d["near_plane"], positive=True),
        "far_plane": _number("far_plane", d["far_plane"], positive=True),
        "touch_threshold": _number("touch_threshold", d["touch_threshold"], positive=True, hi=1.0),
        "jpeg_quality": _number("jpeg_quality", d["jpeg_quality"], integer=True, lo=1, hi=100),
    }
    _multiple("control_rate", out["control_rate"], out["sample_rate"], "sample_rate")
    _multiple("physics_rate", out["physics_rate"], out["control_rate"], "control_rate")
    if out["far_plane"] <= out["near_plane"]:
        raise ParamError(f"{SECTION}.far_plane", f"must be beyond near_plane ({out['near_plane']})")
    limit = min(SPEED_LIMIT_DEG_S.values())
    if out["u_max"] > limit:
        raise ParamError(f"{SECTION}.u_max", f"{out['u_max']} deg/s is above the joints' speed limit "
                         f"({limit} deg/s)")
    return out


def _choices(d: dict) -> dict:
    """The named options: sine, pattern, image format, the render worker."""
    if d["sine"] not in SINES:
        raise ParamError(f"{SECTION}.sine", f"expected one of {sorted(SINES)}, got {d['sine']!r}")
    if d["pattern"] not in PATTERNS:
        raise ParamError(f"{SECTION}.pattern", f"expected one of {list(PATTERNS)}, got {d['pattern']!r}")
    if d["pattern"] == "out_and_back" and d["sine"] != "half":
        raise ParamError(f"{SECTION}.pattern", "out_and_back needs sine: half (a full sine comes back within "
                         f"its cycle), got sine: {d['sine']}")
    if d["image_format"] not in ("png", "jpeg"):
        raise ParamError(f"{SECTION}.image_format", f"expected 'png' or 'jpeg', got {d['image_format']!r}")
    if not isinstance(d["parallel_render"], bool):
        raise ParamError(f"{SECTION}.parallel_render", f"expected true or false, got {d['parallel_render']!r}")
    return {k: d[k] for k in ("sine", "pattern", "image_format", "parallel_render")}


def _shape(d: dict) -> dict:
    """The home posture, the outward reach and the keyboard's place."""
    home = d["home"]
    if not isinstance(home, dict) or set(home) != set(JOINTS):
        raise ParamError(f"{SECTION}.home", f"expected a mapping of every joint {list(JOINTS)} to a fraction "
                         f"of its box in [0, 1], got {home!r}")
    reach = d["reach"]
    if not isinstance(reach, (list, tuple)) or len(reach) != 2:
        raise ParamError(f"{SECTION}.reach", f"expected [low, high], shares in [0, 1], got {reach!r}")
    reach = tuple(_number(f"reach[{i}]", v, lo=0.0, hi=1.0) for i, v in enumerate(reach))
    if reach[0] > reach[1]:
        raise ParamError(f"{SECTION}.reach", f"low ({reach[0]}) must not be above high ({reach[1]})")
    kp = d["keyboard_position"]
    if not isinstance(kp, (list, tuple)) or len(kp) != 3:
        raise ParamError(f"{SECTION}.keyboard_position", f"expected [x, y, z] in metres, got {kp!r}")
    tip = d.get("fingertip")
    if tip is not None:
        if not isinstance(tip, (list, tuple)) or len(tip) != 4:
            raise ParamError(f"{SECTION}.fingertip", f"expected [x, y, z, radius] in metres (the hand link's frame) "
                             f"or null, got {tip!r}")
        tip = tuple(_number(f"fingertip[{i}]", v, lo=-0.2, hi=0.2) for i, v in enumerate(tip[:3])) + \
            (_number("fingertip[3]", tip[3], positive=True, hi=0.02),)
    return {"home": {j: _number(f"home.{j}", home[j], lo=0.0, hi=1.0) for j in JOINTS}, "reach": reach,
            "keyboard_position": tuple(_number(f"keyboard_position[{i}]", v) for i, v in enumerate(kp)),
            "fingertip": tip}


def _joint_limits(lims) -> dict:
    """Every joint's [low, high] box, inside the model's range and around the start pose."""
    if not isinstance(lims, dict):
        raise ParamError(f"{SECTION}.joint_limits", f"expected a mapping joint -> [low, high], got {lims!r}")
    model = urdf_arm_limits_deg()
    for key in lims:
        if key not in JOINTS:
            raise ParamError(f"{SECTION}.joint_limits.{key}", f"unknown joint; expected one of {list(JOINTS)}")
    checked = {}
    for j in JOINTS:
        key = f"joint_limits.{j}"
        if j not in lims:
            raise ParamError(f"{SECTION}.{key}", "missing")
        pair = lims[j]
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise ParamError(f"{SECTION}.{key}", f"expected [low, high] in degrees, got {pair!r}")
        lo, hi = (_number(key, v) for v in pair)
        if lo >= hi:
            raise ParamError(f"{SECTION}.{key}", f"low ({lo}) must be below high ({hi})")
        if lo < model[j][0] - 1e-6 or hi > model[j][1] + 1e-6:
            raise ParamError(f"{SECTION}.{key}", f"[{lo}, {hi}] leaves the model's range "
                             f"[{model[j][0]:.1f}, {model[j][1]:.1f}]")
        if not lo <= START_DEG[j] <= hi:
            raise ParamError(f"{SECTION}.{key}", f"must contain the start pose ({START_DEG[j]} deg)")
        checked[j] = (lo, hi)
    return checked


def load(path) -> BabbleConfig:
    source = str(path)
    doc = P.load_yaml(path)  # a file that is missing, unreadable or not a YAML mapping: ParamError
    if SECTION not in doc:
        raise ParamError(SECTION, "section missing", source=source)
    try:
        return from_dict(doc[SECTION])
    except ParamError as exc:
        raise ParamError(exc.key, exc.problem, source=source) from None
