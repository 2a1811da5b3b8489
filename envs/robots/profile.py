"""Robot profiles: one small YAML file per robot, loaded into frozen dataclasses and validated.

A profile is everything that differs between robots for the MAC controller and the
simulated hardware: the body, the pan-tilt camera, the base's motion steps, the motion
and image noise, and the landmark's colour as this robot's camera sees it. A new robot
is one more YAML file; no code changes (see ``docs/platforms.md``).

Units: metres, degrees, seconds; image sizes ``(width, height)`` in pixels; colour
thresholds in OpenCV's HSV (H 0-179, S and V 0-255).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

#: Where the shipped profiles live (inside the installed package).
PROFILE_PACKAGE = "mac_envs.robots.profiles"

# The kinds of value a field may hold; each field names its kind in its metadata.
_POSITIVE = "a number > 0"
_NON_NEGATIVE = "a number >= 0"
_NUMBER = "a number"
_FOV = "an angle in degrees, 0 < fov < 180"
_RANGE = "a list [min, max] of two numbers with min < max"
_SIZE = "a list [width, height] of two integers >= 8"
_HSV = "a list [H, S, V] of integers, H in 0..179, S and V in 0..255"
_GAIN = "a list [r, g, b] of three numbers > 0"


def _kind(kind: str) -> Any:
    return field(metadata={"kind": kind})


@dataclass(frozen=True)
class BodyProfile:
    """
    The robot's body, a box centred on the robot's pose.

    :param length_m: front to back; the robot's front is ``length_m / 2`` ahead of its pose.
    :param width_m: side to side.
    :param height_m: overall height (for pictures; the camera height is separate).
    :param occluder_height_m: height of the body part around and below the camera that can hide the
        floor in front of the robot (e.g. a base deck); the simulated camera sees it as a box of
        ``length_m x width_m x occluder_height_m``.
    """

    length_m: float = _kind(_POSITIVE)
    width_m: float = _kind(_POSITIVE)
    height_m: float = _kind(_POSITIVE)
    occluder_height_m: float = _kind(_NON_NEGATIVE)


@dataclass(frozen=True)
class CameraProfile:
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
    :param colour_gain_rgb: the sensor's colour response (white balance) applied to the scene's colours.
    """

    image_size: tuple[int, int] = _kind(_SIZE)
    hfov_deg: float = _kind(_FOV)
    vfov_deg: float = _kind(_FOV)
    pan_range_deg: tuple[float, float] = _kind(_RANGE)
    tilt_range_deg: tuple[float, float] = _kind(_RANGE)
    pan_step_deg: float = _kind(_POSITIVE)
    tilt_step_deg: float = _kind(_POSITIVE)
    slew_deg_per_s: float = _kind(_POSITIVE)
    height_m: float = _kind(_POSITIVE)
    forward_offset_m: float = _kind(_NUMBER)
    colour_gain_rgb: tuple[float, float, float] = _kind(_GAIN)

    @property
    def pixels_per_pan_step(self) -> float:
        """The landmark's shift in the image (px, at the image centre) for one pan action."""
        width = self.image_size[0]
        focal = (width / 2) / math.tan(math.radians(self.hfov_deg) / 2)
        return focal * math.tan(math.radians(self.pan_step_deg))

    @property
    def pixels_per_tilt_step(self) -> float:
        """The landmark's shift in the image (px, at the image centre) for one tilt action."""
        height = self.image_size[1]
        focal = (height / 2) / math.tan(math.radians(self.vfov_deg) / 2)
        return focal * math.tan(math.radians(self.tilt_step_deg))


@dataclass(frozen=True)
class BaseProfile:
    """
    The base's motion actions.

    :param step_m: translation of one forward/backward action.
    :param rotate_step_deg: rotation of one rotate-left/right action.
    :param tick_s: seconds per controller tick (one camera and one base action at most).
    """

    step_m: float = _kind(_POSITIVE)
    rotate_step_deg: float = _kind(_POSITIVE)
    tick_s: float = _kind(_POSITIVE)


@dataclass(frozen=True)
class NoiseProfile:
    """
    Noise of the simulated hardware (standard deviations). Only the platform reads it.

    :param image_std: per-pixel, per-channel image noise in grey levels (0-10).
    :param translation_frac: relative error of one translation (0.05 = 5 %).
    :param rotation_frac: relative error of one rotation.
    :param head_deg: error of the head's actual angle against the angle it reports, per move.
    :param gait_sway_m: sideways displacement per translation step (walking robots).
    :param heading_drift_deg: heading change per translation step (walking robots veer).
    :param camera_shake_deg: per-frame jitter of the camera's yaw, pitch and roll (walking robots).
    """

    image_std: float = _kind(_NON_NEGATIVE)
    translation_frac: float = _kind(_NON_NEGATIVE)
    rotation_frac: float = _kind(_NON_NEGATIVE)
    head_deg: float = _kind(_NON_NEGATIVE)
    gait_sway_m: float = _kind(_NON_NEGATIVE)
    heading_drift_deg: float = _kind(_NON_NEGATIVE)
    camera_shake_deg: float = _kind(_NON_NEGATIVE)


@dataclass(frozen=True)
class LandmarkProfile:
    """
    The landmark's colour as this robot's camera sees it: OpenCV HSV thresholds for ``cv2.inRange``.

    :param hsv_low: lower bound ``(H, S, V)``.
    :param hsv_high: upper bound ``(H, S, V)``, element-wise >= ``hsv_low``.
    """

    hsv_low: tuple[int, int, int] = _kind(_HSV)
    hsv_high: tuple[int, int, int] = _kind(_HSV)


@dataclass(frozen=True)
class Profile:
    """
    One robot, as data. Load it with :func:`load_profile`.

    :param name: the robot's name (``"peoplebot"``, ``"aibo"``, ...).
    :param body: see :class:`BodyProfile`.
    :param camera: see :class:`CameraProfile`.
    :param base: see :class:`BaseProfile`.
    :param noise: see :class:`NoiseProfile`.
    :param landmark: see :class:`LandmarkProfile`.
    :param source: the file it was loaded from ("" if built in code).
    """

    name: str
    body: BodyProfile
    camera: CameraProfile
    base: BaseProfile
    noise: NoiseProfile
    landmark: LandmarkProfile
    source: str = field(default="", compare=False)


_SECTIONS: dict[str, type] = {
    "body": BodyProfile,
    "camera": CameraProfile,
    "base": BaseProfile,
    "noise": NoiseProfile,
    "landmark": LandmarkProfile,
}


def known_profiles() -> tuple[str, ...]:
    """The names of the shipped profiles, sorted."""
    folder = resources.files(PROFILE_PACKAGE)
    return tuple(sorted(p.name[: -len(".yml")] for p in folder.iterdir() if p.name.endswith(".yml")))


def profile_path(name: str) -> Path:
    """The file of a shipped profile. An unknown name raises ``ValueError`` listing the known ones."""
    names = known_profiles()
    if name not in names:
        raise ValueError(f"unknown robot profile {name!r}; known profiles: {', '.join(names)} (or pass a .yml path)")
    return Path(str(resources.files(PROFILE_PACKAGE).joinpath(f"{name}.yml")))


def load_profile(name_or_path: str | Path | Profile) -> Profile:
    """
    Load and validate a robot profile.

    :param name_or_path: a shipped profile's name (see :func:`known_profiles`), or the path of a YAML
        file (anything ending in ``.yml``/``.yaml`` or containing a path separator), or a ``Profile``
        (returned as it is).
    :return: the validated, frozen ``Profile``.
    :raises ValueError: for an unknown name (listing the known ones), a missing file, or any missing,
        unknown, mistyped or out-of-range field (naming the file and the field).
    """
    if isinstance(name_or_path, Profile):
        return name_or_path
    text = str(name_or_path)
    is_path = isinstance(name_or_path, Path) or text.endswith((".yml", ".yaml")) or "/" in text or "\\" in text
    path = Path(text) if is_path else profile_path(text)
    if not path.is_file():
        raise ValueError(f"robot profile file {str(path)!r} does not exist")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML: {error}") from error
    return profile_from_dict(data, source=str(path))


def profile_from_dict(data: Any, source: str = "<dict>") -> Profile:
    """
    Build and validate a ``Profile`` from a mapping shaped like the YAML files.

    :param data: ``{"name": ..., "body": {...}, "camera": {...}, "base": {...}, "noise": {...}, "landmark": {...}}``.
    :param source: what to call the data in error messages (the file's path).
    :raises ValueError: naming ``source`` and the bad field.
    """
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a profile must be a mapping of sections, got {type(data).__name__}")
    expected = {"name", *_SECTIONS}
    unknown = sorted(set(data) - expected)
    if unknown:
        raise ValueError(f"{source}: unknown field(s) {unknown}; expected {sorted(expected)}")
    if "name" not in data:
        raise ValueError(f"{source}: missing field 'name'")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{source}: field 'name' must be a non-empty string, got {name!r}")
    sections = {key: _section(cls, key, data.get(key), source) for key, cls in _SECTIONS.items()}
    profile = Profile(name=name, source=source, **sections)
    _check_consistency(profile, source)
    return profile


def _section(cls: type, key: str, data: Any, source: str) -> Any:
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
        values[f.name] = _convert(data[f.name], f.metadata["kind"], where, source)
    return cls(**values)


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _convert(value: Any, kind: str, where: str, source: str) -> Any:
    bad = ValueError(f"{source}: field '{where}' must be {kind}, got {value!r}")
    if kind in (_POSITIVE, _NON_NEGATIVE, _NUMBER, _FOV):
        if not _is_number(value):
            raise bad
        value = float(value)
        ok = {
            _POSITIVE: value > 0,
            _NON_NEGATIVE: value >= 0,
            _NUMBER: True,
            _FOV: 0 < value < 180,
        }[kind]
        if not ok:
            raise bad
        return value
    if not isinstance(value, (list, tuple)):
        raise bad
    if kind == _RANGE:
        if len(value) != 2 or not all(_is_number(v) for v in value) or not value[0] < value[1]:
            raise bad
        return (float(value[0]), float(value[1]))
    if kind == _SIZE:
        if len(value) != 2 or not all(_is_int(v) and v >= 8 for v in value):
            raise bad
        return (int(value[0]), int(value[1]))
    if kind == _HSV:
        if len(value) != 3 or not all(_is_int(v) for v in value):
            raise bad
        if not (0 <= value[0] <= 179 and 0 <= value[1] <= 255 and 0 <= value[2] <= 255):
            raise bad
        return (int(value[0]), int(value[1]), int(value[2]))
    if kind == _GAIN:
        if len(value) != 3 or not all(_is_number(v) and v > 0 for v in value):
            raise bad
        return (float(value[0]), float(value[1]), float(value[2]))
    raise AssertionError(f"unhandled field kind {kind!r}")  # pragma: no cover


def _check_consistency(profile: Profile, source: str) -> None:
    """The rules between fields, each naming the field it blames."""
    camera, body, noise, landmark = profile.camera, profile.body, profile.noise, profile.landmark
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
    if noise.image_std > 10:
        problems.append(f"field 'noise.image_std' must be <= 10 grey levels (mild noise), got {noise.image_std}")
    if any(a > b for a, b in zip(landmark.hsv_low, landmark.hsv_high)):
        problems.append(
            f"field 'landmark.hsv_high' must be element-wise >= landmark.hsv_low {landmark.hsv_low}, "
            f"got {landmark.hsv_high}"
        )
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))
