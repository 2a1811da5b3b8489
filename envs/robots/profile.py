"""Robot profiles of the simulator: one small YAML file per robot, loaded into frozen dataclasses and validated.

A profile is a platform spec (:class:`mac_envs.platform.PlatformSpec`: the body, the pan-tilt camera, the
base's motion steps and the landmark's colour as this robot's camera sees it, everything a real robot's
driver fills in too) plus a ``simulator`` section that only the simulated hardware reads: the camera's
colour response and the motion and image noise. A new robot is one more YAML file; no code changes (see
``docs/platforms.md``).

Units: metres, degrees, seconds; image sizes ``(width, height)`` in pixels; colour thresholds in OpenCV's
HSV (H 0-179, S and V 0-255).

A profile file's ``name`` is its file's name (``aibo.yml`` holds ``name: aibo``). A variant of a robot
kept under another file name states that it is a copy: ``copy_of: aibo`` beside ``name: aibo``
(:func:`mac_envs.platform.check_file_name`). A key given twice in one mapping is refused, naming the
file, the key and its line.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from mac_envs.platform import (
    GAIN,
    NON_NEGATIVE,
    PlatformSpec,
    PlatformView,
    check_file_name,
    platform_from_dict,
    read_yaml,
    section,
    spec_field,
)

#: Where the shipped profiles live (inside the installed package).
PROFILE_PACKAGE = "mac_envs.robots.profiles"
#: The top-level key of the simulator-only section.
SIMULATOR = "simulator"


@dataclass(frozen=True)
class NoiseProfile:
    """
    Noise of the simulated hardware (standard deviations). Only the simulator reads it.

    :param image_std: per-pixel, per-channel image noise in grey levels (0-10).
    :param translation_frac: relative error of one translation (0.05 = 5 %).
    :param rotation_frac: relative error of one rotation.
    :param head_deg: error of the head's actual angle against the angle it reports, per move.
    :param gait_sway_m: sideways displacement per translation step (walking robots).
    :param heading_drift_deg: heading change per translation step (walking robots veer).
    :param camera_shake_deg: per-frame jitter of the camera's yaw, pitch and roll (walking robots).
    """

    image_std: float = spec_field(NON_NEGATIVE)
    translation_frac: float = spec_field(NON_NEGATIVE)
    rotation_frac: float = spec_field(NON_NEGATIVE)
    head_deg: float = spec_field(NON_NEGATIVE)
    gait_sway_m: float = spec_field(NON_NEGATIVE)
    heading_drift_deg: float = spec_field(NON_NEGATIVE)
    camera_shake_deg: float = spec_field(NON_NEGATIVE)


@dataclass(frozen=True)
class SimulatorProfile:
    """
    What only the simulated hardware reads.

    :param colour_gain_rgb: the simulated sensor's colour response (white balance) applied to the scene's colours.
    :param noise: see :class:`NoiseProfile`.
    """

    colour_gain_rgb: tuple[float, float, float]
    noise: NoiseProfile


@dataclass(frozen=True)
class Profile(PlatformView):
    """
    One simulated robot, as data: its platform spec and its simulator section. Load it with :func:`load_profile`.

    The platform's sections are read through it (``profile.camera``, ``profile.base``, ...), so a profile can
    be passed wherever a :class:`~mac_envs.platform.PlatformSpec` is expected.

    :param platform: the platform spec, what the MAC layer reads.
    :param simulator: see :class:`SimulatorProfile`.
    :param source: the file it was loaded from ("" if built in code).
    """

    platform: PlatformSpec
    simulator: SimulatorProfile
    source: str = field(default="", compare=False)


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


def resolve_profile_path(name_or_path: str | Path) -> Path:
    """The file a profile name or path names: a shipped profile's name (see :func:`known_profiles`), or a
    path (anything ending in ``.yml``/``.yaml`` or containing a path separator)."""
    text = str(name_or_path)
    is_path = isinstance(name_or_path, Path) or text.endswith((".yml", ".yaml")) or "/" in text or "\\" in text
    return Path(text) if is_path else profile_path(text)


def load_profile(name_or_path: str | Path | Profile) -> Profile:
    """
    Load and validate a robot profile.

    :param name_or_path: a shipped profile's name (see :func:`known_profiles`), or the path of a YAML
        file (anything ending in ``.yml``/``.yaml`` or containing a path separator), or a ``Profile``
        (returned as it is).
    :return: the validated, frozen ``Profile``.
    :raises ValueError: for an unknown name (listing the known ones), a missing file, a key given twice, a
        ``name`` that is not the file's (without ``copy_of``), or any missing, unknown, mistyped or
        out-of-range field (naming the file and the field).
    """
    if isinstance(name_or_path, Profile):
        return name_or_path
    path = resolve_profile_path(name_or_path)
    data = read_yaml(path)
    check_file_name(data, path)
    return profile_from_dict(data, source=str(path))


def profile_from_dict(data: Any, source: str = "<dict>") -> Profile:
    """
    Build and validate a ``Profile`` from a mapping shaped like the YAML files.

    :param data: ``{"name": ..., "body": {...}, "camera": {...}, "base": {...}, "landmark": {...},
        "simulator": {"colour_gain_rgb": [...], "noise": {...}}}``.
    :param source: what to call the data in error messages (the file's path).
    :raises ValueError: naming ``source`` and the bad field.
    """
    platform = platform_from_dict(data, source, extra=(SIMULATOR,))
    simulator = data.get(SIMULATOR)
    if simulator is None:
        raise ValueError(
            f"{source}: missing field '{SIMULATOR}' (a section with 'colour_gain_rgb' and 'noise'; only the "
            f"simulator reads it, a real robot's platform spec has none)"
        )
    if not isinstance(simulator, dict):
        raise ValueError(f"{source}: field '{SIMULATOR}' must be a mapping, got {simulator!r}")
    unknown = sorted(set(simulator) - {"colour_gain_rgb", "noise"})
    if unknown:
        raise ValueError(
            f"{source}: unknown field(s) {[f'{SIMULATOR}.{u}' for u in unknown]}; expected ['colour_gain_rgb', 'noise']"
        )
    if "colour_gain_rgb" not in simulator:
        raise ValueError(f"{source}: missing field '{SIMULATOR}.colour_gain_rgb' ({GAIN})")
    gain = section(_Gain, SIMULATOR, {"colour_gain_rgb": simulator["colour_gain_rgb"]}, source).colour_gain_rgb
    noise = section(NoiseProfile, f"{SIMULATOR}.noise", simulator.get("noise"), source)
    if noise.image_std > 10:
        raise ValueError(
            f"{source}: field '{SIMULATOR}.noise.image_std' must be <= 10 grey levels (mild noise), "
            f"got {noise.image_std}"
        )
    return Profile(platform=platform, simulator=SimulatorProfile(gain, noise), source=source)


@dataclass(frozen=True)
class _Gain:
    colour_gain_rgb: tuple[float, float, float] = spec_field(GAIN)


def with_noise(profile: Profile, **changes: float) -> Profile:
    """``profile`` with some noise fields changed (e.g. ``with_noise(p, head_deg=0.0)``)."""
    noise = dataclasses.replace(profile.simulator.noise, **changes)
    return dataclasses.replace(profile, simulator=dataclasses.replace(profile.simulator, noise=noise))
