"""The platform contract, in one place: what a robot is to the MAC controller, and the data it is described by.

This is the paper's per-robot "main function" layer ("Constraints Placed on the Control Architecture"):
everything above it (recognition, search, the mappings, the coupling, the trained units) is the same code on
every robot. A robot is a :class:`PlatformSpec` (data) and four operations (:class:`Robot`).

- :class:`PlatformSpec`: what a driver for a real robot fills in, and nothing simulator-only: the body's
  size, the pan/tilt camera's geometry, image size, ranges, steps and slew rate, the base's moves, and the
  landmark's colour as this camera sees it. :func:`platform_from_dict` validates one, naming the bad field.
  The simulator's profile (:class:`mac_envs.robots.Profile`) is a platform spec plus a ``simulator``
  section (noise, colour response) that only the simulator reads.
- :class:`Robot`: ``platform``, ``read_image``, ``read_pan_tilt``, ``command_pan_tilt``, ``command_base``.
- :class:`Start` and :data:`RobotFactory`: where a trial starts, and what makes a robot for it.
- :class:`GroundTruth`: what a robot may know only to score a trial (distance to the landmark, contact,
  goal-entry distance).
- :func:`goal_entry_distance_cm`: the distance at which the centred landmark first maps into the
  navigation unit's goal node, from the platform's geometry alone.

Writing a driver for a real robot (for example a ROS 2 node)
------------------------------------------------------------
Implement a class with the members of :class:`Robot`; it need not inherit from anything (``Robot`` is a
:class:`typing.Protocol`, checked structurally). Then
``MACController(camera_unit, navigation_unit).run(MyRobot(...))`` drives it. ``CONTRIBUTING.md`` has the
recipe and ``tests/example_driver.py`` an example tested against a fake robot.

- ``platform``: a :class:`PlatformSpec`, usually ``load_platform("my_robot.yml")`` (a robot profile file
  without its ``simulator`` section).
- ``read_image()``: the latest camera frame as an ``(height, width, 3)`` ``uint8`` RGB array, row 0 at the
  top, at ``platform.camera.image_size``. Over ROS 2: the last ``sensor_msgs/Image`` converted with
  ``cv_bridge`` (``desired_encoding="rgb8"``), taken *after* the previous command has settled.
- ``read_pan_tilt()``: ``(pan_deg, tilt_deg)`` as the head reports them. ``pan`` 0 is straight ahead,
  positive to the LEFT (counter-clockwise seen from above); ``tilt`` 0 is level, positive UP.
- ``command_pan_tilt(action)``: one camera action, the grid envs' own indices (:mod:`mac_envs.contract`):
  ``0`` tilt up, ``1`` tilt down, ``2`` pan left, ``3`` pan right, each by ``platform.camera.tilt_step_deg``
  / ``pan_step_deg``. Block until the move is done. Return ``False`` (and do not move) if the move would
  pass the pan/tilt range.
- ``command_base(action)``: one base motion: ``0`` forward, ``1`` backward (by ``platform.base.step_m``),
  ``2`` rotate left, ``3`` rotate right (by ``platform.base.rotate_step_deg``). Block until done. Return
  ``False`` if refused (a bumper or range sensor says the move would collide).

Directions matter: tilting up must move the landmark DOWN the image and panning left must move it RIGHT
(Fig. 9); with that, trained units pass their action indices straight through.

Units: metres, degrees, seconds; image sizes ``(width, height)`` in pixels; colour thresholds in OpenCV's
HSV (H 0-179, S and V 0-255). Nothing here imports ``sb3_mac``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import yaml

# The kinds of value a field may hold; each field names its kind in its metadata.
POSITIVE = "a number > 0"
NON_NEGATIVE = "a number >= 0"
NUMBER = "a number"
FOV = "an angle in degrees, 0 < fov < 180"
RANGE = "a list [min, max] of two numbers with min < max"
#: The largest image a camera may have: each side at most this many pixels ...
MAX_IMAGE_SIDE = 4096
#: ... and at most this many pixels in all (4096 x 2048, 8.4 Mpx: a 24 MiB RGB frame; the simulator renders
#: several float arrays of that size per frame, so a larger camera would take gigabytes).
MAX_IMAGE_PIXELS = 4096 * 2048
SIZE = (
    f"a list [width, height] of two integers >= 8, each at most {MAX_IMAGE_SIDE} and width x height at most "
    f"{MAX_IMAGE_PIXELS} pixels ({MAX_IMAGE_PIXELS / 1e6:.1f} Mpx)"
)
HSV = "a list [H, S, V] of integers, H in 0..179, S and V in 0..255"
GAIN = "a list [r, g, b] of three numbers > 0"


def wrap_deg(angle_deg: float) -> float:
    """An angle in degrees wrapped into ``[-180, 180)``: ``(angle + 180) % 360 - 180``, the one wrap of headings,
    bearings and turns (also of hue differences) everywhere in the project.

    :param angle_deg: any angle, degrees.
    """
    return (angle_deg + 180.0) % 360.0 - 180.0


def focal_length_px(side_px: float, fov_deg: float) -> float:
    """A pinhole camera's focal length in pixels along one image axis: ``(side / 2) / tan(fov / 2)``.

    :param side_px: the image's width (for ``fx``) or height (for ``fy``), pixels.
    :param fov_deg: the field of view along that axis, degrees.
    """
    return (side_px / 2) / math.tan(math.radians(fov_deg) / 2)


def spec_field(kind: str) -> Any:
    """A dataclass field whose metadata names its kind (one of the module's kind constants)."""
    return field(metadata={"kind": kind})


@dataclass(frozen=True)
class BodySpec:
    """
    The robot's body, a box centred on the robot's pose.

    :param length_m: front to back; the robot's front is ``length_m / 2`` ahead of its pose.
    :param width_m: side to side.
    :param height_m: overall height (for pictures; the camera height is separate).
    :param occluder_height_m: height of the body part around and below the camera that can hide the
        floor in front of the robot (e.g. a base deck); the simulated camera sees it as a box of
        ``length_m x width_m x occluder_height_m``.
    """

    length_m: float = spec_field(POSITIVE)
    width_m: float = spec_field(POSITIVE)
    height_m: float = spec_field(POSITIVE)
    occluder_height_m: float = spec_field(NON_NEGATIVE)


@dataclass(frozen=True)
class CameraSpec:
    """
    The pan-tilt camera. ``pan_deg`` 0 is straight ahead, positive LEFT; ``tilt_deg`` 0 is level, positive UP.

    :param image_size: ``(width, height)`` in pixels.
    :param hfov_deg: horizontal field of view.
    :param vfov_deg: vertical field of view (pixels need not be square).
    :param pan_range_deg: ``(min, max)``; it contains 0 (straight ahead).
    :param tilt_range_deg: ``(min, max)`` = (most down, most up); min < 0, the camera can look down.
    :param pan_step_deg: the angle of one pan action.
    :param tilt_step_deg: the angle of one tilt action.
    :param slew_deg_per_s: the head's slowest axis speed (for tick budgets).
    :param height_m: height of the camera's optical centre above the floor (the pan-tilt pivot).
    :param forward_offset_m: the optical centre's distance ahead of the robot's pose, at most ``length_m / 2``.
    """

    image_size: tuple[int, int] = spec_field(SIZE)
    hfov_deg: float = spec_field(FOV)
    vfov_deg: float = spec_field(FOV)
    pan_range_deg: tuple[float, float] = spec_field(RANGE)
    tilt_range_deg: tuple[float, float] = spec_field(RANGE)
    pan_step_deg: float = spec_field(POSITIVE)
    tilt_step_deg: float = spec_field(POSITIVE)
    slew_deg_per_s: float = spec_field(POSITIVE)
    height_m: float = spec_field(POSITIVE)
    forward_offset_m: float = spec_field(NUMBER)

    @property
    def focal_px(self) -> tuple[float, float]:
        """``(fx, fy)``: the focal lengths in pixels along the image's width and height
        (:func:`focal_length_px`; pixels need not be square)."""
        return focal_length_px(self.image_size[0], self.hfov_deg), focal_length_px(self.image_size[1], self.vfov_deg)

    @property
    def pixels_per_pan_step(self) -> float:
        """The landmark's shift in the image (px, at the image centre) for one pan action."""
        return self.focal_px[0] * math.tan(math.radians(self.pan_step_deg))

    @property
    def pixels_per_tilt_step(self) -> float:
        """The landmark's shift in the image (px, at the image centre) for one tilt action."""
        return self.focal_px[1] * math.tan(math.radians(self.tilt_step_deg))


@dataclass(frozen=True)
class BaseSpec:
    """
    The base's motion actions.

    :param step_m: translation of one forward/backward action.
    :param rotate_step_deg: rotation of one rotate-left/right action.
    :param tick_s: seconds per controller tick (one camera and one base action at most).
    """

    step_m: float = spec_field(POSITIVE)
    rotate_step_deg: float = spec_field(POSITIVE)
    tick_s: float = spec_field(POSITIVE)


@dataclass(frozen=True)
class LandmarkSpec:
    """
    The landmark's colour as this robot's camera sees it: OpenCV HSV thresholds for ``cv2.inRange``.

    :param hsv_low: lower bound ``(H, S, V)``.
    :param hsv_high: upper bound ``(H, S, V)``, element-wise >= ``hsv_low``.
    """

    hsv_low: tuple[int, int, int] = spec_field(HSV)
    hsv_high: tuple[int, int, int] = spec_field(HSV)


@dataclass(frozen=True)
class PlatformSpec:
    """
    One robot platform, as the MAC layer sees it: no simulator-only field. Load one with :func:`load_platform`.

    :param name: the robot's name (``"peoplebot"``, ``"aibo"``, ...).
    :param body: see :class:`BodySpec`.
    :param camera: see :class:`CameraSpec`.
    :param base: see :class:`BaseSpec`.
    :param landmark: see :class:`LandmarkSpec`.
    :param source: the file it was loaded from ("" if built in code).
    """

    name: str
    body: BodySpec
    camera: CameraSpec
    base: BaseSpec
    landmark: LandmarkSpec
    source: str = field(default="", compare=False)

    @property
    def platform(self) -> PlatformSpec:
        """The spec itself (a simulator profile's :attr:`platform` is its spec), so either can be passed."""
        return self


#: The sections of a platform spec, by key.
PLATFORM_SECTIONS: dict[str, type] = {
    "body": BodySpec,
    "camera": CameraSpec,
    "base": BaseSpec,
    "landmark": LandmarkSpec,
}


class PlatformView:
    """The platform's sections read through an object that holds a :class:`PlatformSpec` as ``platform`` (a
    simulator's robot profile, which adds its own section beside them), so that it can be passed wherever a
    platform spec is expected."""

    platform: PlatformSpec

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.platform.name

    @property
    def body(self) -> BodySpec:
        """The platform's body."""
        return self.platform.body

    @property
    def camera(self) -> CameraSpec:
        """The platform's camera."""
        return self.platform.camera

    @property
    def base(self) -> BaseSpec:
        """The platform's base."""
        return self.platform.base

    @property
    def landmark(self) -> LandmarkSpec:
        """The landmark's colour thresholds."""
        return self.platform.landmark


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader that refuses a key given twice in one mapping (plain YAML keeps the last silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class reports it
                break
            if first is not None:
                problem = f"duplicate key {key!r} on line {line} (first given on line {first})"
                raise yaml.constructor.ConstructorError(None, None, problem, key_node.start_mark)
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> Any:
    """The data of a YAML file; a missing file, invalid YAML or a key given twice in one mapping raises a
    ValueError naming the file (and the key and its line)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"robot profile file {str(path)!r} does not exist")
    text = path.read_text()
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.constructor.ConstructorError as error:
        if error.problem and error.problem.startswith("duplicate key"):
            raise ValueError(f"{path}: {error.problem}; each key may be given once") from error
        raise ValueError(f"{path}: not valid YAML: {error}") from error
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML: {error}") from error


#: The top-level key that states a profile file is a copy of a named profile (see :func:`check_file_name`).
COPY_OF = "copy_of"


def check_file_name(data: Any, path: str | Path) -> None:
    """A profile file's ``name`` must be its file's name without ``.yml`` (``peoplebot.yml`` holds
    ``name: peoplebot``), so a name always finds its file and two files never pass for one robot; or the
    file states it is a copy: ``copy_of: <name>``, equal to its ``name`` (a variant of a robot kept under
    another file name, e.g. ``dim_light.yml`` with ``name: peoplebot`` and ``copy_of: peoplebot``).

    :raises ValueError: naming the file, its name and both fixes.
    """
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        return  # platform_from_dict names what is wrong
    path = Path(path)
    name, copy_of = data["name"], data.get(COPY_OF)
    if copy_of is not None:
        if copy_of != name:
            raise ValueError(
                f"{path}: field '{COPY_OF}' must be the profile's own name {name!r} (this file is a copy of the "
                f"robot {name!r}), got {copy_of!r}"
            )
        return
    if name != path.stem:
        raise ValueError(
            f"{path}: field 'name' is {name!r} but the file is named {path.name!r}: name the file {name}.yml, "
            f"set 'name: {path.stem}', or state that it is a copy with '{COPY_OF}: {name}'"
        )


def load_platform(path: str | Path, ignore: tuple[str, ...] = ("simulator",)) -> PlatformSpec:
    """
    Load and validate a platform spec from a YAML file: a robot profile, whose ``simulator`` section (if any)
    is left out.

    :param path: the YAML file.
    :param ignore: top-level sections to leave out.
    :raises ValueError: for a missing file or any missing, unknown, mistyped or out-of-range field, naming
        the file and the field.
    """
    data = read_yaml(path)
    check_file_name(data, path)
    if isinstance(data, dict):
        data = {key: value for key, value in data.items() if key not in ignore}
    return platform_from_dict(data, source=str(path))


def platform_from_dict(data: Any, source: str = "<dict>", extra: tuple[str, ...] = ()) -> PlatformSpec:
    """
    Build and validate a :class:`PlatformSpec` from a mapping shaped like the YAML files.

    :param data: ``{"name": ..., "body": {...}, "camera": {...}, "base": {...}, "landmark": {...}}``, and
        optionally ``"copy_of": <name>`` (see :func:`check_file_name`; a file's loader checks it).
    :param source: what to call the data in error messages (the file's path).
    :param extra: further top-level keys the caller reads itself (they are not checked here).
    :raises ValueError: naming ``source`` and the bad field.
    """
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a profile must be a mapping of sections, got {type(data).__name__}")
    expected = {"name", COPY_OF, *PLATFORM_SECTIONS, *extra}
    unknown = sorted(set(data) - expected)
    if unknown:
        raise ValueError(f"{source}: unknown field(s) {unknown}; expected {sorted(expected)}")
    if "name" not in data:
        raise ValueError(f"{source}: missing field 'name'")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{source}: field 'name' must be a non-empty string, got {name!r}")
    if COPY_OF in data and data[COPY_OF] != name:
        raise ValueError(f"{source}: field '{COPY_OF}' must be the profile's own name {name!r}, got {data[COPY_OF]!r}")
    sections = {key: section(cls, key, data.get(key), source) for key, cls in PLATFORM_SECTIONS.items()}
    platform = PlatformSpec(name=name, source=source, **sections)
    _check_platform(platform, source)
    return platform


def section(cls: type, key: str, data: Any, source: str, converter: Callable[..., Any] | None = None) -> Any:
    """One section of a profile: ``cls`` built from the mapping ``data`` (found under ``key`` in ``source``),
    every field converted and checked by the kind its metadata names (by :func:`convert`, or by ``converter``,
    called as ``converter(value, kind, where, source)``, for a profile with kinds of its own)."""
    converter = convert if converter is None else converter
    if data is None:
        raise ValueError(
            f"{source}: missing field '{key}' (a section with {[f.name for f in dataclasses.fields(cls)]})"
        )
    if not isinstance(data, dict):
        raise ValueError(f"{source}: field '{key}' must be a mapping, got {data!r}")
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ValueError(f"{source}: unknown field(s) {[f'{key}.{u}' for u in unknown]}; expected {names}")
    values = {}
    for f in dataclasses.fields(cls):
        where = f"{key}.{f.name}"
        if f.name not in data:
            raise ValueError(f"{source}: missing field '{where}' ({f.metadata['kind']})")
        values[f.name] = converter(data[f.name], f.metadata["kind"], where, source)
    return cls(**values)


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def convert(value: Any, kind: str, where: str, source: str) -> Any:
    """``value`` checked against ``kind`` (one of the module's field kinds) and converted; a ValueError names
    ``source``, the field ``where`` and what was expected."""
    bad = ValueError(f"{source}: field '{where}' must be {kind}, got {value!r}")
    if kind in (POSITIVE, NON_NEGATIVE, NUMBER, FOV):
        if not _is_number(value):
            raise bad
        value = float(value)
        ok = {
            POSITIVE: value > 0,
            NON_NEGATIVE: value >= 0,
            NUMBER: True,
            FOV: 0 < value < 180,
        }[kind]
        if not ok:
            raise bad
        return value
    if not isinstance(value, (list, tuple)):
        raise bad
    if kind == RANGE:
        if len(value) != 2 or not all(_is_number(v) for v in value) or not value[0] < value[1]:
            raise bad
        return (float(value[0]), float(value[1]))
    if kind == SIZE:
        if len(value) != 2 or not all(_is_int(v) and 8 <= v <= MAX_IMAGE_SIDE for v in value):
            raise bad
        if value[0] * value[1] > MAX_IMAGE_PIXELS:
            raise ValueError(f"{source}: field '{where}' must be {kind}, got {value!r} ({value[0] * value[1]} pixels)")
        return (int(value[0]), int(value[1]))
    if kind == HSV:
        if len(value) != 3 or not all(_is_int(v) for v in value):
            raise bad
        if not (0 <= value[0] <= 179 and 0 <= value[1] <= 255 and 0 <= value[2] <= 255):
            raise bad
        return (int(value[0]), int(value[1]), int(value[2]))
    if kind == GAIN:
        if len(value) != 3 or not all(_is_number(v) and v > 0 for v in value):
            raise bad
        return (float(value[0]), float(value[1]), float(value[2]))
    raise AssertionError(f"unhandled field kind {kind!r}")  # pragma: no cover


def _check_platform(platform: PlatformSpec, source: str) -> None:
    """The rules between fields, each naming the field it blames."""
    camera, body, landmark = platform.camera, platform.body, platform.landmark
    problems = []
    lo, hi = camera.pan_range_deg
    if not lo <= 0 <= hi:
        problems.append(f"field 'camera.pan_range_deg' must contain 0 (straight ahead), got {camera.pan_range_deg}")
    lo, hi = camera.tilt_range_deg
    if not lo < 0:
        problems.append(
            f"field 'camera.tilt_range_deg' must reach below 0 (the camera looks down at the landmark at the "
            f"robot's base), got {camera.tilt_range_deg}"
        )
    for axis in ("pan", "tilt"):
        step = getattr(camera, f"{axis}_step_deg")
        lo, hi = getattr(camera, f"{axis}_range_deg")
        if step >= hi - lo:
            problems.append(f"field 'camera.{axis}_step_deg' must be smaller than the {axis} range, got {step}")
    if camera.forward_offset_m > body.length_m / 2:
        problems.append(
            f"field 'camera.forward_offset_m' must be <= body.length_m / 2 = {body.length_m / 2} (the camera is "
            f"part of the body; the robot's front is the body's front), got {camera.forward_offset_m}"
        )
    if camera.height_m <= body.occluder_height_m:
        problems.append(
            f"field 'body.occluder_height_m' must be below camera.height_m = {camera.height_m}, "
            f"got {body.occluder_height_m}"
        )
    if any(a > b for a, b in zip(landmark.hsv_low, landmark.hsv_high)):
        problems.append(
            f"field 'landmark.hsv_high' must be element-wise >= landmark.hsv_low {landmark.hsv_low}, "
            f"got {landmark.hsv_high}"
        )
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))


# ------------------------------------------------------------------------------- goal-entry distance
def goal_entry_distance_cm(
    platform: PlatformSpec, tilt_deg: float, landmark_height_m: float, landmark_radius_m: float
) -> float:
    """
    The robot's front-to-landmark distance (cm) at which the landmark, centred in the image at pan 0, is seen
    at camera tilt ``tilt_deg``: the goal-entry distance when ``tilt_deg`` is the tilt at which the centred
    landmark first maps into the navigation unit's goal node. Bounded below by contact (0) and by the body
    hiding the landmark's centre.

    With the camera's optical centre at height ``h_c`` and ``f`` ahead of the pose, the body's front at
    ``L / 2``, the landmark's centre at height ``h_l`` and its radius ``r``: the centred landmark's centre is
    ``d = (h_c - h_l) / tan(-tilt)`` ahead of the camera, so the front-to-surface distance is
    ``d + f - L/2 - r``. The body (a box of height ``h_o``) hides the centre while
    ``d < (h_c - h_l) (L/2 - f) / (h_c - h_o)``. At a tilt >= the landmark's elevation from afar (level or
    above, for a landmark below the camera) no finite distance centres it: ``inf``.

    :param platform: the platform (its camera and body geometry).
    :param tilt_deg: the camera tilt, degrees (positive up).
    :param landmark_height_m: the height of the landmark's centre above the floor.
    :param landmark_radius_m: the landmark's radius.
    """
    for name, value in (("tilt_deg", tilt_deg), ("landmark_height_m", landmark_height_m),
                        ("landmark_radius_m", landmark_radius_m)):  # fmt: skip
        if not (isinstance(value, numbers.Real) and math.isfinite(value)):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
    cam, body = platform.camera, platform.body
    drop = cam.height_m - landmark_height_m
    if drop <= 0 or tilt_deg >= 0:
        return math.inf
    ahead = cam.forward_offset_m - body.length_m / 2 - landmark_radius_m
    d = drop / math.tan(math.radians(-tilt_deg))
    distance = d + ahead
    overhang = body.length_m / 2 - cam.forward_offset_m
    if overhang > 0 and body.occluder_height_m > 0:
        d_hidden = drop * overhang / (cam.height_m - body.occluder_height_m)
        distance = max(distance, d_hidden + ahead)
    return 100.0 * max(distance, 0.0)


# ------------------------------------------------------------------------------------------ robot
@runtime_checkable
class Robot(Protocol):
    """A robot with a pan/tilt camera and a base, as the MAC controller sees it (see the module docstring)."""

    platform: PlatformSpec

    def read_image(self) -> np.ndarray:
        """The current camera frame, ``(height, width, 3)`` uint8 RGB."""
        ...

    def read_pan_tilt(self) -> tuple[float, float]:
        """``(pan_deg, tilt_deg)``: pan positive left, tilt positive up."""
        ...

    def command_pan_tilt(self, action: int) -> bool:
        """One camera action (0 tilt up, 1 tilt down, 2 pan left, 3 pan right); False if refused at a limit."""
        ...

    def command_base(self, action: int) -> bool:
        """One base action (0 forward, 1 backward, 2 rotate left, 3 rotate right); False if refused."""
        ...


def check_robot(robot: Any) -> None:
    """Raise a ValueError naming what is missing if ``robot`` does not implement :class:`Robot`."""
    missing = [
        name
        for name in ("platform", "read_image", "read_pan_tilt", "command_pan_tilt", "command_base")
        if not hasattr(robot, name)
    ]
    if missing:
        raise ValueError(
            f"robot {robot!r} does not implement the Robot interface (mac_envs.platform.Robot): missing {missing}"
        )


# ----------------------------------------------------------------------------- starts and ground truth
@dataclass(frozen=True)
class Start:
    """Where a trial starts: the landmark's bearing from the robot, its distance, and the seed of the robot's
    noise (and of any draws the trial makes).

    :param bearing_deg: the landmark's bearing from the robot's heading, positive LEFT, in ``[-180, 180]``.
    :param distance_m: the distance from the robot's pose to the landmark, > 0; None: the platform's default.
    :param seed: the seed, an integer >= 0.
    """

    bearing_deg: float
    distance_m: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.bearing_deg, bool) or not isinstance(self.bearing_deg, (int, float)):
            raise ValueError(f"Start.bearing_deg must be a number of degrees, got {self.bearing_deg!r}")
        if not (math.isfinite(self.bearing_deg) and -180.0 <= self.bearing_deg <= 180.0):
            raise ValueError(f"Start.bearing_deg must lie in [-180, 180] degrees, got {self.bearing_deg!r}")
        if self.distance_m is not None and (
            isinstance(self.distance_m, bool)
            or not isinstance(self.distance_m, (int, float))
            or not (math.isfinite(self.distance_m) and self.distance_m > 0)
        ):
            raise ValueError(f"Start.distance_m must be a finite number > 0 (metres) or None, got {self.distance_m!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"Start.seed must be an integer >= 0, got {self.seed!r}")


#: Makes the robot a trial runs on, placed for a start: for a simulated robot, a new simulation; for a real
#: one, a driver that asks the operator to place the landmark (or checks it) before it returns.
RobotFactory = Callable[[Start], Robot]


@runtime_checkable
class GroundTruth(Protocol):
    """What a robot may know besides its sensors, only to score a trial (never to control it).

    A simulator knows all three; a real robot with a tape measure or a motion-capture system may implement
    them. A trial on a robot without them reports n/a, never a number.
    """

    def distance_cm(self) -> float:
        """The distance (cm) from the robot's front edge to the landmark's near surface (0 at contact)."""
        ...

    def in_contact(self) -> bool:
        """Whether the robot's body touches the landmark."""
        ...

    def goal_entry_distance_cm(self, tilt_deg: float) -> float:
        """The front-to-landmark distance (cm) at which the landmark, centred in the image at pan 0, is seen at
        camera tilt ``tilt_deg``: the goal-entry distance when ``tilt_deg`` is the tilt at which the centred
        landmark first maps into the navigation unit's goal node (:func:`goal_entry_distance_cm` with this
        robot's landmark)."""
        ...


def ground_truth(robot: Any) -> GroundTruth | None:
    """``robot`` as a :class:`GroundTruth` if it implements one, else None."""
    return robot if isinstance(robot, GroundTruth) else None
