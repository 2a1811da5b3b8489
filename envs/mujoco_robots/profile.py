"""MuJoCo robot profiles: a platform spec plus a ``mujoco`` section, one YAML file per robot, validated.

A MuJoCo profile has the platform sections of every robot (``name``, ``body``, ``camera``, ``base``,
``landmark``: :class:`mac_envs.platform.PlatformSpec`, what the MAC layer reads) and, instead of our own
simulator's ``simulator`` section, a ``mujoco`` section with the MJCF's physical values that the platform
sections do not state: the physics step, the base's masses, wheels, casters, friction, damping and servo
gains, the head's speeds, masses and gains, and the renderer's cheap visual settings. The MJCF is generated
from both (:mod:`mac_envs.mujoco_robots.mjcf`): the deck is ``body.length_m x body.width_m`` up to
``body.occluder_height_m``, the camera's pivot is at ``camera.height_m`` and ``camera.forward_offset_m``, its
``fovy`` is ``camera.vfov_deg`` at ``camera.image_size``, the joints' ranges are the pan/tilt ranges.

Timing, in simulated seconds: a base action lasts ``base.tick_s`` (the control period), a camera action
``max(pan_step_deg, tilt_step_deg) / slew_deg_per_s`` (:attr:`MujocoProfile.camera_action_s`), so the camera
budget of the paper's 60 s (:func:`mac_envs.contract.camera_budget_ticks`) is 60 simulated seconds of camera
actions. Both are whole physics steps (checked).

A profile file's ``name`` is its file's name (``mujoco-minibot.yml`` holds ``name: mujoco-minibot``); loading
names the file and the field it blames for anything missing, unknown, mistyped, out of range or inconsistent.
Units: metres, degrees, seconds, kilograms, newton-metres; colour thresholds in OpenCV's HSV.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from mac_envs.platform import (
    NON_NEGATIVE,
    POSITIVE,
    PlatformSpec,
    PlatformView,
    check_file_name,
    convert,
    platform_from_dict,
    read_yaml,
    section,
    spec_field,
)

#: Where the shipped MuJoCo profiles live (inside the installed package).
PROFILE_PACKAGE = "mac_envs.mujoco_robots.profiles"
#: The top-level key of the MuJoCo-only section.
MUJOCO = "mujoco"
#: The landmark every MuJoCo scene holds: an orange ball of this radius resting on the floor (as our simulator's).
LANDMARK_RADIUS_M = 0.05

# Field kinds of the mujoco section beyond mac_envs.platform's.
NOISE = "a number in [0, 0.2] (a relative error's standard deviation)"
COUNT = "an integer >= 0"
TIMESTEP = "a number of seconds in (0, 0.01] (MuJoCo's step; larger steps make the contacts unstable)"
#: The pan/tilt head's housing needs this much height between the deck's top and the camera's pivot.
HEAD_CLEARANCE_M = 0.04
#: Two angles within this many degrees are equal (the square-pixel check of the field of view).
FOV_TOLERANCE_DEG = 0.1
#: A duration is a whole number of physics steps if it is within this fraction of a step of one.
STEP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class MujocoBase:
    """The wheeled base: a deck box on two driven wheels (a differential drive, axle under the pose) and two
    ball casters, front and back. A base action is a wheel-speed command held for one tick (``base.tick_s``): the
    wheels' setpoints advance at ``step_m / tick_s`` (a turn: ``rotate_step_deg / tick_s``) and the servos follow
    them with their inertia, so consecutive moves run on without stopping and each one's displacement differs.

    :param mass_kg: the deck's mass (the base's body without mast, wheels and head).
    :param mast_mass_kg: the mast's mass (from the deck up to the head).
    :param ground_clearance_m: the deck's underside above the floor.
    :param wheel_radius_m: the driven wheels' radius.
    :param wheel_width_m: their width.
    :param wheel_mass_kg: each wheel's mass.
    :param track_m: the distance between the wheels' centres.
    :param caster_radius_m: the ball casters' radius.
    :param wheel_friction: the wheels' sliding friction coefficient on the floor.
    :param caster_friction: the casters' sliding friction coefficient on the floor (their drag).
    :param wheel_damping: the wheel joints' damping, N m s/rad (gearbox losses).
    :param wheel_armature: the wheel joints' armature, kg m^2 (the motor's rotor through the gearbox).
    :param wheel_kp: the wheel servos' position gain, N m/rad (MuJoCo ``position`` actuators on the wheel angle).
    :param wheel_kv: their velocity gain, N m s/rad.
    :param wheel_torque_nm: the wheel motors' torque limit.
    :param wheel_noise_frac: per move and wheel, the relative error of the turn the wheel servo is given (encoder
        and wheel-size error); seeded per robot.
    """

    mass_kg: float = spec_field(POSITIVE)
    mast_mass_kg: float = spec_field(POSITIVE)
    ground_clearance_m: float = spec_field(POSITIVE)
    wheel_radius_m: float = spec_field(POSITIVE)
    wheel_width_m: float = spec_field(POSITIVE)
    wheel_mass_kg: float = spec_field(POSITIVE)
    track_m: float = spec_field(POSITIVE)
    caster_radius_m: float = spec_field(POSITIVE)
    wheel_friction: float = spec_field(POSITIVE)
    caster_friction: float = spec_field(POSITIVE)
    wheel_damping: float = spec_field(NON_NEGATIVE)
    wheel_armature: float = spec_field(NON_NEGATIVE)
    wheel_kp: float = spec_field(POSITIVE)
    wheel_kv: float = spec_field(NON_NEGATIVE)
    wheel_torque_nm: float = spec_field(POSITIVE)
    wheel_noise_frac: float = spec_field(NOISE)


@dataclass(frozen=True)
class MujocoHead:
    """The pan/tilt head: two hinge joints (pan about the vertical, tilt about the sideways axis through the
    camera's optical centre), each driven by a MuJoCo ``position`` actuator whose setpoint moves at the axis's speed.

    :param pan_speed_deg_s: the pan setpoint's speed.
    :param tilt_speed_deg_s: the tilt setpoint's speed.
    :param pan_mass_kg: the mass turned by the pan joint (besides the tilt part).
    :param tilt_mass_kg: the mass turned by the tilt joint (the camera).
    :param damping: both joints' damping, N m s/rad.
    :param armature: both joints' armature, kg m^2.
    :param kp: both servos' position gain, N m/rad.
    :param kv: both servos' velocity gain, N m s/rad.
    :param torque_nm: both servos' torque limit.
    """

    pan_speed_deg_s: float = spec_field(POSITIVE)
    tilt_speed_deg_s: float = spec_field(POSITIVE)
    pan_mass_kg: float = spec_field(POSITIVE)
    tilt_mass_kg: float = spec_field(POSITIVE)
    damping: float = spec_field(NON_NEGATIVE)
    armature: float = spec_field(NON_NEGATIVE)
    kp: float = spec_field(POSITIVE)
    kv: float = spec_field(NON_NEGATIVE)
    torque_nm: float = spec_field(POSITIVE)


@dataclass(frozen=True)
class MujocoVisual:
    """The renderer's quality settings (MJCF ``<visual><quality .../>``): 0 and 0 are the cheap ones that a software
    rasteriser draws in about a millisecond.

    :param shadowsize: the shadow map's size in pixels; 0: no shadows.
    :param offsamples: the off-screen buffer's multisamples; 0: no multisampling.
    """

    shadowsize: int = spec_field(COUNT)
    offsamples: int = spec_field(COUNT)


@dataclass(frozen=True)
class MujocoSpec:
    """What only the MuJoCo platform reads: the MJCF's physical values and its visual settings.

    :param timestep_s: the physics step (MJCF ``<option timestep>``).
    :param base: see :class:`MujocoBase`.
    :param head: see :class:`MujocoHead`.
    :param visual: see :class:`MujocoVisual`.
    """

    timestep_s: float
    base: MujocoBase
    head: MujocoHead
    visual: MujocoVisual


@dataclass(frozen=True)
class MujocoProfile(PlatformView):
    """One MuJoCo robot, as data: its platform spec and its ``mujoco`` section (load one with
    :func:`load_mujoco_profile`). The platform's sections are read through it, so it can be passed wherever a
    :class:`~mac_envs.platform.PlatformSpec` or a robot profile is expected.

    :param platform: the platform spec, what the MAC layer reads.
    :param mujoco: see :class:`MujocoSpec`.
    :param source: the file it was loaded from ("" if built in code).
    """

    platform: PlatformSpec
    mujoco: MujocoSpec
    source: str = field(default="", compare=False)

    @property
    def camera_action_s(self) -> float:
        """Simulated seconds of one camera action: ``max(pan_step_deg, tilt_step_deg) / slew_deg_per_s``."""
        camera = self.camera
        return max(camera.pan_step_deg, camera.tilt_step_deg) / camera.slew_deg_per_s

    def steps(self, seconds: float) -> int:
        """``seconds`` in whole physics steps."""
        return max(1, round(seconds / self.mujoco.timestep_s))


# ------------------------------------------------------------------------------------------ loading
def known_mujoco_profiles() -> tuple[str, ...]:
    """The names of the shipped MuJoCo profiles, sorted."""
    folder = resources.files(PROFILE_PACKAGE)
    return tuple(sorted(p.name[: -len(".yml")] for p in folder.iterdir() if p.name.endswith(".yml")))


def mujoco_profile_path(name_or_path: str | Path) -> Path:
    """The file a MuJoCo profile's name or path names: a shipped profile's name (see :func:`known_mujoco_profiles`)
    or a path (anything ending in ``.yml``/``.yaml`` or containing a path separator).

    :raises ValueError: an unknown name, listing the known ones.
    """
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith((".yml", ".yaml")) or "/" in text or "\\" in text:
        return Path(text)
    names = known_mujoco_profiles()
    if text not in names:
        raise ValueError(f"unknown MuJoCo robot profile {text!r}; known: {', '.join(names)} (or pass a .yml path)")
    return Path(str(resources.files(PROFILE_PACKAGE).joinpath(f"{text}.yml")))


def load_mujoco_profile(name_or_path: str | Path | MujocoProfile) -> MujocoProfile:
    """Load and validate a MuJoCo robot profile.

    :param name_or_path: a shipped profile's name, a ``.yml`` path, or a :class:`MujocoProfile` (returned as it is).
    :raises ValueError: for an unknown name, a missing file, a key given twice, a ``name`` that is not the file's,
        or any missing, unknown, mistyped, out-of-range or inconsistent field (naming the file and the field).
    """
    if isinstance(name_or_path, MujocoProfile):
        return name_or_path
    path = mujoco_profile_path(name_or_path)
    data = read_yaml(path)
    check_file_name(data, path)
    return mujoco_profile_from_dict(data, source=str(path))


def mujoco_profile_from_dict(data: Any, source: str = "<dict>") -> MujocoProfile:
    """Build and validate a :class:`MujocoProfile` from a mapping shaped like the YAML files.

    :param data: the platform sections and ``"mujoco": {"timestep_s": ..., "base": {...}, "head": {...},
        "visual": {...}}``.
    :param source: what to call the data in error messages (the file's path).
    :raises ValueError: naming ``source`` and the bad field.
    """
    if isinstance(data, dict) and "simulator" in data:
        raise ValueError(
            f"{source}: field 'simulator' belongs to our own simulator's profiles (mac_envs.robots); a MuJoCo "
            f"profile has a '{MUJOCO}' section instead"
        )
    platform = platform_from_dict(data, source, extra=(MUJOCO,))
    raw = data.get(MUJOCO)
    if raw is None:
        raise ValueError(
            f"{source}: missing field '{MUJOCO}' (a section with 'timestep_s', 'base', 'head' and 'visual': the "
            f"MJCF's physical values)"
        )
    if not isinstance(raw, dict):
        raise ValueError(f"{source}: field '{MUJOCO}' must be a mapping, got {raw!r}")
    expected = ["timestep_s", "base", "head", "visual"]
    unknown = sorted(set(raw) - set(expected))
    if unknown:
        raise ValueError(f"{source}: unknown field(s) {[f'{MUJOCO}.{u}' for u in unknown]}; expected {expected}")
    if "timestep_s" not in raw:
        raise ValueError(f"{source}: missing field '{MUJOCO}.timestep_s' ({TIMESTEP})")
    timestep = _convert(raw["timestep_s"], TIMESTEP, f"{MUJOCO}.timestep_s", source)
    spec = MujocoSpec(
        timestep_s=timestep,
        base=section(MujocoBase, f"{MUJOCO}.base", raw.get("base"), source, _convert),
        head=section(MujocoHead, f"{MUJOCO}.head", raw.get("head"), source, _convert),
        visual=section(MujocoVisual, f"{MUJOCO}.visual", raw.get("visual"), source, _convert),
    )
    profile = MujocoProfile(platform=platform, mujoco=spec, source=source)
    _check_profile(profile, source)
    return profile


def _convert(value: Any, kind: str, where: str, source: str) -> Any:
    """``value`` checked against ``kind`` (this module's kinds, else :func:`mac_envs.platform.convert`'s)."""
    if kind not in (NOISE, COUNT, TIMESTEP):
        return convert(value, kind, where, source)
    bad = ValueError(f"{source}: field '{where}' must be {kind}, got {value!r}")
    if kind == COUNT:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
            raise bad
        return int(value)
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise bad
    value = float(value)
    ok = {NOISE: 0 <= value <= 0.2, TIMESTEP: 0 < value <= 0.01}[kind]
    if not ok:
        raise bad
    return value


def _whole_steps(seconds: float, timestep: float) -> bool:
    steps = seconds / timestep
    return round(steps) >= 1 and abs(steps - round(steps)) <= STEP_TOLERANCE * max(1.0, steps)


def square_pixel_hfov_deg(vfov_deg: float, image_size: tuple[int, int]) -> float:
    """The horizontal field of view of square pixels at vertical field of view ``vfov_deg`` (MuJoCo's ``fovy``)."""
    width, height = image_size
    return math.degrees(2 * math.atan(math.tan(math.radians(vfov_deg) / 2) * width / height))


def _check_profile(profile: MujocoProfile, source: str) -> None:
    """The rules between fields that the MJCF needs, each naming the field it blames."""
    camera, body, base = profile.camera, profile.body, profile.base
    mj = profile.mujoco
    wheels, head = mj.base, mj.head
    problems = []
    hfov = square_pixel_hfov_deg(camera.vfov_deg, camera.image_size)
    if abs(hfov - camera.hfov_deg) > FOV_TOLERANCE_DEG:
        problems.append(
            f"field 'camera.hfov_deg' must be {hfov:.2f} (MuJoCo renders square pixels: camera.vfov_deg "
            f"{camera.vfov_deg:g} is its fovy at {camera.image_size[0]}x{camera.image_size[1]}), "
            f"got {camera.hfov_deg:g}"
        )
    if not _whole_steps(base.tick_s, mj.timestep_s):
        problems.append(
            f"field 'base.tick_s' must be a whole number of physics steps (mujoco.timestep_s {mj.timestep_s:g}), "
            f"got {base.tick_s:g}"
        )
    slowest = min(head.pan_speed_deg_s, head.tilt_speed_deg_s)
    if camera.slew_deg_per_s > slowest:
        problems.append(
            f"field 'camera.slew_deg_per_s' must be <= the head's slower setpoint speed (mujoco.head "
            f"pan_speed_deg_s / tilt_speed_deg_s) {slowest:g}, got {camera.slew_deg_per_s:g}"
        )
    if not _whole_steps(profile.camera_action_s, mj.timestep_s):
        problems.append(
            f"field 'camera.slew_deg_per_s' must make a camera action (max(pan_step_deg, tilt_step_deg) / "
            f"slew_deg_per_s = {profile.camera_action_s:.6g} s) a whole number of physics steps "
            f"(mujoco.timestep_s {mj.timestep_s:g}), got {camera.slew_deg_per_s:g}"
        )
    if wheels.track_m + wheels.wheel_width_m > body.width_m:
        problems.append(
            f"field 'mujoco.base.track_m' must leave the wheels inside the body: track_m + wheel_width_m <= "
            f"body.width_m {body.width_m:g}, got {wheels.track_m:g}"
        )
    if 2 * wheels.wheel_radius_m > body.length_m:
        problems.append(
            f"field 'mujoco.base.wheel_radius_m' must be <= body.length_m / 2 = {body.length_m / 2:g}, "
            f"got {wheels.wheel_radius_m:g}"
        )
    if wheels.ground_clearance_m >= wheels.wheel_radius_m:
        problems.append(
            f"field 'mujoco.base.ground_clearance_m' must be below mujoco.base.wheel_radius_m "
            f"{wheels.wheel_radius_m:g} (the wheels reach the floor below the deck), got {wheels.ground_clearance_m:g}"
        )
    if wheels.ground_clearance_m > LANDMARK_RADIUS_M:
        problems.append(
            f"field 'mujoco.base.ground_clearance_m' must be <= the landmark ball's radius {LANDMARK_RADIUS_M:g} m "
            f"(the deck's front meets the ball's equator, so the front-to-ball distance is the ground truth), "
            f"got {wheels.ground_clearance_m:g}"
        )
    if not wheels.ground_clearance_m / 2 <= wheels.caster_radius_m <= body.length_m / 4:
        problems.append(
            f"field 'mujoco.base.caster_radius_m' must lie in [ground_clearance_m / 2, body.length_m / 4] = "
            f"[{wheels.ground_clearance_m / 2:g}, {body.length_m / 4:g}] (a caster reaches the deck and fits under "
            f"it), got {wheels.caster_radius_m:g}"
        )
    if body.occluder_height_m <= wheels.ground_clearance_m:
        problems.append(
            f"field 'body.occluder_height_m' must be above mujoco.base.ground_clearance_m "
            f"{wheels.ground_clearance_m:g} (the deck is the box between them), got {body.occluder_height_m:g}"
        )
    if camera.height_m < body.occluder_height_m + HEAD_CLEARANCE_M:
        problems.append(
            f"field 'camera.height_m' must be at least body.occluder_height_m + {HEAD_CLEARANCE_M:g} = "
            f"{body.occluder_height_m + HEAD_CLEARANCE_M:g} (room for the pan/tilt head above the deck), "
            f"got {camera.height_m:g}"
        )
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))
