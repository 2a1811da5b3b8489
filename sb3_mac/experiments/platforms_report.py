"""``docs/platforms.md`` (``scripts/platforms_doc.py``): every robot profile value with its reason, and the numbers
derived from them (:func:`document`), and ``docs/platforms_frames.png``, each robot's first frame and a close-up as
its camera renders them (:func:`write_frames`).

The reasons are the trailing comments of the profile files (``envs/robots/profiles/*.yml``), so the files stay the
one source; every number in the document comes from the files or the code.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from mac_envs.robots import (
    DEFAULT_LANDMARK_DISTANCE_M,
    LANDMARK_RADIUS_M,
    LANDMARK_RGB,
    SimulatedRobot,
    World,
    known_profiles,
    load_profile,
    profile_path,
)
from mac_envs.robots.world import AMBIENT

_LINE = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_]+):(?P<value>[^#]*)(#\s*(?P<why>.*))?$")


def profile_rows(name: str) -> list[tuple[str, str, str]]:
    """``(field, value, reason)`` per leaf field of a profile file, in file order.

    :param name: a known robot's name (or a profile file's path).
    """
    rows, sections = [], []  # the open sections, (indent, key), outermost first
    for line in profile_path(name).read_text().splitlines():
        match = _LINE.match(line)
        if not match:
            continue
        key, value, indent = match["key"], match["value"].strip(), len(match["indent"])
        sections = [(depth, section) for depth, section in sections if depth < indent]
        if not value:  # a section header, at any depth (simulator: noise:)
            sections.append((indent, key))
            continue
        rows.append((".".join([*(s for _, s in sections), key]), value, (match["why"] or "").strip()))
    return rows


def hue_of(rgb: np.ndarray) -> float:
    """OpenCV hue (0-179) of one RGB colour.

    :param rgb: the colour, three values 0-255.
    """
    r, g, b = (float(c) for c in rgb)
    top, low = max(r, g, b), min(r, g, b)
    if top == low:
        return 0.0
    if top == r:
        hue = 60 * ((g - b) / (top - low) % 6)
    elif top == g:
        hue = 60 * ((b - r) / (top - low) + 2)
    else:
        hue = 60 * ((r - g) / (top - low) + 4)
    return hue / 2


def derived_rows() -> list[str]:
    """The derived numbers' table, one row per robot: pixels per camera step, the ball's size and hue as seen,
    the tilt at contact and the goal-entry distances."""
    lines = [
        "| robot | px per pan step | px per tilt step | pixel floor (half a step) | ball at "
        f"{DEFAULT_LANDMARK_DISTANCE_M:g} m (px across) | landmark hue seen (OpenCV) | tilt at contact | "
        "goal-entry distance at the lowest tilt (cm) | body hides the ball below (cm) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name in known_profiles():
        profile = load_profile(name)
        cam, body = profile.camera, profile.body
        robot = SimulatedRobot(profile, seed=0)
        drop = cam.height_m - LANDMARK_RADIUS_M
        contact_tilt = -math.degrees(math.atan2(drop, body.length_m / 2 + LANDMARK_RADIUS_M - cam.forward_offset_m))
        seen = math.hypot(DEFAULT_LANDMARK_DISTANCE_M - cam.forward_offset_m, drop)
        across = 2 * robot.camera.fx * math.tan(math.asin(LANDMARK_RADIUS_M / seen))
        hue = hue_of(robot.camera.colour(LANDMARK_RGB))
        hidden = robot.goal_entry_distance_cm(-89.999)
        lines.append(
            f"| {name} | {cam.pixels_per_pan_step:.1f} | {cam.pixels_per_tilt_step:.1f} | "
            f"{cam.pixels_per_pan_step / 2:.1f} x {cam.pixels_per_tilt_step / 2:.1f} | {across:.0f} | {hue:.1f} | "
            f"{contact_tilt:.1f} deg | {robot.goal_entry_distance_cm(cam.tilt_range_deg[0]):.1f} | "
            f"{'none' if hidden == 0 else f'{hidden:.1f}'} |"
        )
    return lines


def write_frames(path: Path) -> None:
    """Each robot's first frame (landmark 20 deg left, at the start distance) above a close-up looking down at it,
    one column per robot, every frame captioned (:func:`sb3_mac.plotting.frame_grid`).

    :param path: the PNG to write.
    """
    from sb3_mac.plotting import frame_grid

    columns = []
    for name in known_profiles():
        far = SimulatedRobot(name, landmark_bearing_deg=20.0, seed=0).read_image()
        near = SimulatedRobot(name, landmark_distance_m=0.45, seed=0).read_image()
        size = f"{far.shape[1]}x{far.shape[0]} px"
        columns.append(
            (
                name,
                [
                    (f"first frame ({size}), landmark 20 deg left at {DEFAULT_LANDMARK_DISTANCE_M:g} m", far),
                    ("close-up: landmark straight ahead, 0.45 m from the centre", near),
                ],
            )
        )
    frame_grid(columns, path, "Each robot's camera as the simulator renders it (docs/platforms.md)")


def document() -> str:
    """The whole of ``docs/platforms.md``: the platform boundary, the simulated world, the derived numbers and every
    profile's values with their reasons."""
    world = World.around(1.0, 0.0)
    blue, green = world.distractors
    parts = [
        "# Robot platforms: profiles and the simulated robot",
        "",
        "Generated by `python scripts/platforms_doc.py` from the profile files and the code; do not edit by hand.",
        "",
        "## The platform boundary",
        "",
        "The MAC controller reads a robot through four operations and the robot's profile, nothing else:",
        "",
        "| operation | returns | meaning |",
        "|---|---|---|",
        "| `read_image()` | `(h, w, 3)` uint8 RGB | the camera image at the profile's resolution, row 0 at the top |",
        "| `read_pan_tilt()` | `(pan_deg, tilt_deg)` | the head's angles as it reports them; pan + = left, "
        "tilt + = up |",
        "| `command_pan_tilt(action)` | `bool` | one camera action (0 tilt up, 1 tilt down, 2 pan left, "
        "3 pan right) by the profile's step; `False` if at a limit |",
        "| `command_base(action)` | `bool` | one base action (0 forward, 1 backward, 2 rotate left, "
        "3 rotate right); `False` if refused (collision) |",
        "",
        "The action numbers are those of `CameraGrid-v0` and `NavigationGrid-v0`, so a trained unit's action "
        "passes through unchanged. `mac_envs.robots.SimulatedRobot` implements the four operations in a simulated "
        "world. A real robot is one more class with the same four methods (for example a ROS 2 node that "
        "subscribes to the camera topic and the head's joint states and publishes head and velocity commands), "
        "plus a profile file for it; nothing else changes. A new simulated robot is a profile file alone: "
        "`SimulatedRobot('path/to/newbot.yml')`.",
        "",
        "`load_profile(name_or_path)` validates a file on load: a missing or unknown field, a wrong type, an "
        "inverted range, a non-positive field of view or an inconsistent value is refused with a `ValueError` "
        "that names the file and the field; an unknown robot name lists the known ones "
        f"({', '.join(known_profiles())}).",
        "",
        "## The simulated world",
        "",
        f"- The floor is the plane z = 0 (RGB {world.floor_rgb}); above the horizon the camera sees a wall "
        f"colour (RGB {world.wall_rgb}).",
        f"- The landmark is an orange ball of radius {LANDMARK_RADIUS_M * 100:g} cm resting on the floor "
        f"(centre {LANDMARK_RADIUS_M * 100:g} cm up), RGB {LANDMARK_RGB}: saturated, below every robot's camera "
        "(the paper assumes a landmark lower than the camera), and orange rather than red because red straddles "
        "the hue circle's 0/179 seam, which one `cv2.inRange` interval cannot span.",
        f"- Two distractors stand 1 m beyond the landmark at +-35 deg of its bearing: a blue cylinder "
        f"(radius {blue.radius * 100:g} cm, {blue.height * 100:g} cm high, RGB {blue.rgb}) and a green ball "
        f"(radius {green.radius * 100:g} cm, RGB {green.rgb}). They are seen during pan sweeps, never on the "
        "straight way to the landmark.",
        "- The robot's pose `(x, y, heading)` is the centre of its body; its front is `length_m / 2` ahead. The "
        "landmark starts at `landmark_distance_m` (default "
        f"{DEFAULT_LANDMARK_DISTANCE_M:g} m) from the pose, at bearing `landmark_bearing_deg` (+ = left).",
        "- The body below the camera is a box `length_m x width_m x occluder_height_m` that the camera renders "
        "(dark grey): it can hide the floor, and the landmark, close in front of a robot whose camera sits behind "
        "its front. Collisions: a move whose body rectangle would overlap the landmark's or a distractor's "
        "footprint circle is refused, and the robot stays put.",
        "",
        "**Rendering.** A pinhole camera at the head's pivot (`camera.height_m`, `camera.forward_offset_m`) with "
        "focal lengths `fx = (w/2) / tan(hfov/2)`, `fy = (h/2) / tan(vfov/2)` (pixels need not be square). The "
        "background is one linear function of the pixel coordinates (the sign of each ray's vertical component), "
        "filled by rows; each solid is ray-cast exactly (sphere, cylinder with its top, box) only inside the "
        "pixel rectangle its bounding box projects to, with a depth buffer for overlaps, so the ball looks right "
        "at the image's edge and from above at close range. Shading is Lambertian from a fixed light, "
        f"between {AMBIENT:g} and 1 of the colour. The simulated camera's `simulator.colour_gain_rgb` tints every "
        "colour, so each robot's thresholds are its own, as the paper says they must be tuned per camera.",
        "",
        "**Noise.** Image: Gaussian per pixel and channel (`simulator.noise.image_std` grey levels, clipped at "
        "3 std; a frame is a window at a seeded random offset into one noise bank per image size). Head: after "
        "each move the actual angle differs from the reported one by `simulator.noise.head_deg` (std). "
        "Base: each move's length and each turn's angle are off by `translation_frac` / `rotation_frac` "
        "(relative std); walking robots "
        "also sway sideways (`gait_sway_m`) and veer (`heading_drift_deg` per step), and their camera shakes "
        "(`camera_shake_deg` per frame in yaw, pitch and roll). One seed drives separate streams for the image, "
        "the base, the head and the shake, so the same seed and the same commands give the same images and "
        "motions.",
        "",
        "**Evaluation members** (ground truth, `mac_envs.platform.GroundTruth`; a real robot need not have them): "
        "`distance_cm()` (front edge to the landmark's near surface), `in_contact()`, "
        "`goal_entry_distance_cm(tilt_deg)`, `pose`, `landmark_visible_in_principle`, "
        "`landmark_pixel()` (where the ball's centre projects now).",
        "",
        "## The goal-entry distance",
        "",
        "`goal_entry_distance_cm(tilt_deg)` (the geometry is `mac_envs.platform.goal_entry_distance_cm`) is the "
        "front-to-landmark distance at which the landmark, centred in the image at "
        "pan 0, is seen at camera tilt `tilt_deg`. With camera height `h_c`, forward offset `f`, body length `L`, "
        "the ball's centre height `h_l` and radius `r`, the centred ball's centre lies "
        "`d = (h_c - h_l) / tan(-tilt)` ahead of the camera, so the distance is `d + f - L/2 - r`. It is bounded "
        "below by collision (0) and by the body hiding the ball's centre, which happens while "
        "`d < (h_c - h_l)(L/2 - f) / (h_c - h_o)` (`h_o` the occluder's height). At a tilt of 0 or above "
        "no finite distance centres a ball below the camera: `inf`. The MAC layer evaluates it at the tilt where "
        "the centred landmark first maps into the navigation unit's goal node, which makes it a property "
        "of the robot and of the navigation grid.",
        "",
        "## Derived numbers",
        "",
        'The step angles follow the paper\'s "roughly ten pixels" per camera move at 640 pixels wide: a step of '
        "about `10 px x hfov / 640`, the same angle for pan and tilt. At each robot's own width that is a shift of "
        "about `10 x width / 640` pixels, so the smallest pixel error the camera unit can leave is about half of "
        "it. The tilt at contact is the tilt that centres the ball when it touches the robot's front: a robot "
        "cannot tilt lower usefully, and a navigation goal band lower than that cannot be reached.",
        "",
        *derived_rows(),
        "",
        "![Each robot's first frame (landmark 20 deg left) and a close-up](platforms_frames.png)",
        "",
        "Rendering speed: see [rendering_benchmark.md](rendering_benchmark.md) "
        "(`python scripts/benchmark_rendering.py`).",
        "",
        "## The profiles, value by value",
        "",
    ]
    for name in known_profiles():
        profile = load_profile(name)
        parts += [f"### {name}", "", "| field | value | why |", "|---|---|---|"]
        parts += [f"| `{field}` | {value} | {why} |" for field, value, why in profile_rows(name)]
        parts += ["", f"Loaded from `envs/robots/profiles/{Path(profile.source).name}`.", ""]
    return "\n".join(parts)
