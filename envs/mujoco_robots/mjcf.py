"""The MJCF of a MuJoCo robot in its room, generated from its profile and a scene.

World frame as our simulator's: x forward at the start, y to the left, z up, metres; the floor is ``z = 0``
and the robot starts with its pose (the centre of its footprint) at the origin, heading along x.

- The robot (:func:`robot_mjcf`): a free ``base`` body whose deck is a box ``body.length_m x body.width_m``
  from ``mujoco.base.ground_clearance_m`` up to ``body.occluder_height_m``; two driven wheels on hinge joints
  (axle under the pose, ``track_m`` apart) and two ball casters; a mast at ``camera.forward_offset_m`` up to
  the head; the head's ``pan`` hinge (vertical axis) and ``tilt`` hinge (sideways axis), both through the
  camera ``eye`` at ``camera.height_m``, whose ``fovy`` is ``camera.vfov_deg``. Four MuJoCo ``position``
  actuators drive the wheels and the head. ``touch`` sensors on sites around the deck's front and back halves
  are the bumpers; ``jointpos`` sensors report pan and tilt. The mast and the head are in geom group 3, which
  renders off by default: the camera sees the deck (which hides the floor in front) but not the housing it sits
  in. The wheels and casters touch the floor alone.
- The room (:class:`Scene`): the landmark, an orange ball resting on the floor; distractors (a blue cylinder,
  a green ball, and a yellow-orange crate whose hue lies within 20 degrees of the landmark's); four walls and
  a ceiling; a ceiling light besides MuJoCo's headlight. Everything but the robot is fixed to the world.

Nothing here imports ``mujoco``: the MJCF is text (:func:`scene_mjcf`), compiled by the robot.
"""

from __future__ import annotations

import colorsys
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from mac_envs.mujoco_robots.profile import LANDMARK_RADIUS_M, MujocoProfile
from mac_envs.platform import wrap_deg

RGB = tuple[int, int, int]

#: The landmark's colour under white light: the orange of our simulator's ball (OpenCV hue about 12).
LANDMARK_RGB: RGB = (240, 110, 20)
#: The distractor whose hue is near the landmark's: a yellow-orange crate (hue about 40 deg, the ball's 24.5).
NEAR_HUE_RGB: RGB = (235, 165, 25)
#: The other distractors: a blue cylinder and a green ball (our simulator's).
BLUE_RGB: RGB = (40, 80, 200)
GREEN_RGB: RGB = (50, 160, 70)
FLOOR_RGB: RGB = (126, 124, 120)
WALL_RGB: RGB = (210, 206, 198)
CEILING_RGB: RGB = (228, 228, 226)
BODY_RGB: RGB = (60, 60, 66)
#: MuJoCo's friction cones and their impedance ratio: elliptic cones with impratio 10, MuJoCo's advice where
#: contacts must not creep (with its default, pyramidal cones at 1, the wheels slip 2-10 % under the casters' drag).
CONE = "elliptic"
IMPRATIO = 10.0
#: The walls' height; the ceiling lies on them.
WALL_HEIGHT_M = 3.0
#: The room reaches this far beyond the farthest object, and is at least ``MIN_ROOM_HALF_M`` from the origin.
ROOM_MARGIN_M = 1.0
MIN_ROOM_HALF_M = 3.0
#: The camera's clipping planes, metres. MuJoCo sets them relative to the model's extent (``visual/map`` znear and
#: zfar times ``statistic/extent``); by default, 1 % of the extent computed from the room, about 15 cm for a 6 m
#: room, which cuts away the near side of a landmark closer than that to the lens (a low camera at its goal sees
#: the ball as a ring). The extent is set here to the room's diagonal, and the near plane to 5 mm: nothing the
#: camera must see is nearer, and the depth buffer still resolves the far wall to millimetres.
NEAR_CLIP_M = 0.005
#: The geom group that the robot's camera (and MuJoCo's default render) leaves out: the mast and the head.
HIDDEN_GROUP = 3
#: The group of the bumpers' sites (never rendered).
SITE_GROUP = 5
#: The group of the wheels' contact spheres (never rendered: the tyres' cylinders are drawn).
COLLISION_GROUP = 4
#: Contact bits of the wheels and casters: they touch the floor (conaffinity 3) and nothing else (the deck, the
#: landmark, the distractors and the walls have MuJoCo's default bits, 1 and 1).
FLOOR_ONLY = {"contype": "2", "conaffinity": "2"}


def hue_deg(rgb: RGB) -> float:
    """The hue of an RGB colour, degrees in [0, 360)."""
    return 360.0 * colorsys.rgb_to_hsv(*(c / 255.0 for c in rgb))[0]


@dataclass(frozen=True)
class Ball:
    """A ball resting on the floor (the landmark or a distractor). ``footprint`` and ``centre`` as our simulator's
    solids, so code reading ``robot.world.landmark`` reads either."""

    name: str
    x: float
    y: float
    radius: float
    rgb: RGB

    @property
    def footprint(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` of the circle it covers on the floor."""
        return (self.x, self.y, self.radius)

    @property
    def centre(self) -> tuple[float, float, float]:
        """Its centre."""
        return (self.x, self.y, self.radius)


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing on the floor."""

    name: str
    x: float
    y: float
    radius: float
    height: float
    rgb: RGB

    @property
    def footprint(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` of the circle it covers on the floor."""
        return (self.x, self.y, self.radius)


@dataclass(frozen=True)
class Crate:
    """A box standing on the floor, turned by ``yaw_deg``."""

    name: str
    x: float
    y: float
    size: float
    yaw_deg: float
    rgb: RGB

    @property
    def footprint(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` of the circle around it on the floor."""
        return (self.x, self.y, self.size * math.sqrt(0.5))


@dataclass(frozen=True)
class Scene:
    """The room around the robot: the landmark, the distractors and the walls' half-size.

    :param landmark: the landmark ball.
    :param distractors: the other objects.
    :param room_half_m: the walls stand at ``x, y = +-room_half_m``.
    """

    landmark: Ball
    distractors: tuple[Ball | Cylinder | Crate, ...] = ()
    room_half_m: float = field(default=MIN_ROOM_HALF_M)

    def __post_init__(self) -> None:
        for solid in (self.landmark, *self.distractors):
            x, y, radius = solid.footprint
            if max(abs(x), abs(y)) + radius > self.room_half_m - 0.05:
                raise ValueError(
                    f"{solid.name} at ({x:.2f}, {y:.2f}) m lies outside the room (walls at +-{self.room_half_m:g} m)"
                )

    @property
    def near_hue(self) -> tuple[Ball | Cylinder | Crate, ...]:
        """The distractors whose hue lies within 20 degrees of the landmark's."""
        target = hue_deg(self.landmark.rgb)
        return tuple(d for d in self.distractors if abs(wrap_deg(hue_deg(d.rgb) - target)) <= 20)

    @classmethod
    def around(cls, landmark_x: float, landmark_y: float, distractors: bool = True) -> Scene:
        """The default room: the orange ball at ``(landmark_x, landmark_y)`` and three distractors beyond it.

        As our simulator's world: a blue cylinder and a green ball 1 m farther from the origin than the landmark,
        at +-35 deg of its bearing; and a yellow-orange crate (hue within 20 deg of the landmark's) 1.5 m farther,
        at +18 deg. None is on the straight way from the origin to the landmark. The room's walls stand
        :data:`ROOM_MARGIN_M` beyond the farthest object.
        """
        for name, value in (("landmark_x", landmark_x), ("landmark_y", landmark_y)):
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number of metres, got {value!r}")
        landmark = Ball("landmark", float(landmark_x), float(landmark_y), LANDMARK_RADIUS_M, LANDMARK_RGB)
        others: tuple[Ball | Cylinder | Crate, ...] = ()
        if distractors:
            reach = math.hypot(landmark_x, landmark_y)
            bearing = math.atan2(landmark_y, landmark_x)

            def at(distance: float, offset_deg: float) -> tuple[float, float]:
                angle = bearing + math.radians(offset_deg)
                return (distance * math.cos(angle), distance * math.sin(angle))

            others = (
                Cylinder("blue_cylinder", *at(reach + 1.0, 35.0), 0.06, 0.30, BLUE_RGB),
                Ball("green_ball", *at(reach + 1.0, -35.0), 0.07, GREEN_RGB),
                Crate("near_hue_crate", *at(reach + 1.5, 18.0), 0.20, 20.0, NEAR_HUE_RGB),
            )
        farthest = max(max(abs(s.footprint[0]), abs(s.footprint[1])) + s.footprint[2] for s in (landmark, *others))
        return cls(landmark, others, max(MIN_ROOM_HALF_M, farthest + ROOM_MARGIN_M))


# ------------------------------------------------------------------------------------------ MJCF text
def _num(value: float) -> str:
    return f"{value:.6g}"


def _vec(*values: float) -> str:
    return " ".join(_num(v) for v in values)


def _rgba(rgb: RGB, alpha: float = 1.0) -> str:
    return _vec(*(c / 255.0 for c in rgb), alpha)


def _sub(parent: ET.Element, tag: str, **attributes: str) -> ET.Element:
    return ET.SubElement(parent, tag, {key.rstrip("_"): value for key, value in attributes.items()})


def scene_mjcf(profile: MujocoProfile, scene: Scene) -> str:
    """The MJCF of the robot of ``profile`` in ``scene``, as text.

    :param profile: the robot (its platform sections and its ``mujoco`` section).
    :param scene: the room.
    """
    mj, camera = profile.mujoco, profile.camera
    width, height = camera.image_size
    root = ET.Element("mujoco", model=profile.name)
    _sub(root, "compiler", angle="radian", autolimits="true")
    _sub(root, "option", timestep=_num(mj.timestep_s), integrator="implicitfast", cone=CONE, impratio=_num(IMPRATIO))
    # The room's diagonal (floor to ceiling corner to corner): the far clipping plane lies just beyond it.
    extent = math.sqrt(2.0 * (2.0 * scene.room_half_m) ** 2 + WALL_HEIGHT_M**2)
    _sub(root, "statistic", extent=_num(extent))
    visual = _sub(root, "visual")
    _sub(visual, "quality", shadowsize=str(mj.visual.shadowsize), offsamples=str(mj.visual.offsamples))
    _sub(visual, "map", znear=_num(NEAR_CLIP_M / extent), zfar="1.1")
    _sub(visual, "global", offwidth=str(max(width, 640)), offheight=str(max(height, 480)))
    _sub(visual, "headlight", ambient="0.3 0.3 0.3", diffuse="0.4 0.4 0.4", specular="0.1 0.1 0.1")
    asset = _sub(root, "asset")
    # A plain floor: a texture's sampling costs a software rasteriser three times the rest of a frame.
    _sub(asset, "material", name="floor", rgba=_rgba(FLOOR_RGB), specular="0.1", shininess="0.1")
    _sub(asset, "material", name="landmark", rgba=_rgba(scene.landmark.rgb), specular="0.3", shininess="0.3")
    _sub(asset, "material", name="matte", specular="0.1", shininess="0.1")
    world = _sub(root, "worldbody")
    _sub(
        world,
        "light",
        name="ceiling",
        directional="true",
        pos="0 0 2.9",
        dir="0.3 0.2 -1",
        diffuse="0.5 0.5 0.5",
        specular="0.2 0.2 0.2",
        castshadow="false",
    )
    half = scene.room_half_m
    # The plane's third size is its rendering grid: 1 m squares, few vertices to light (0.1 m costs a software
    # rasteriser a third more per frame at 460x350).
    _sub(world, "geom", name="floor", type="plane", size=_vec(half, half, 1.0), material="floor", conaffinity="3")
    for name, pos, size in (
        ("wall_front", (half, 0.0), (0.05, half, WALL_HEIGHT_M / 2)),
        ("wall_back", (-half, 0.0), (0.05, half, WALL_HEIGHT_M / 2)),
        ("wall_left", (0.0, half), (half, 0.05, WALL_HEIGHT_M / 2)),
        ("wall_right", (0.0, -half), (half, 0.05, WALL_HEIGHT_M / 2)),
    ):
        _sub(
            world,
            "geom",
            name=name,
            type="box",
            pos=_vec(*pos, WALL_HEIGHT_M / 2),
            size=_vec(*size),
            rgba=_rgba(WALL_RGB),
            material="matte",
        )
    _sub(
        world,
        "geom",
        name="ceiling",
        type="box",
        pos=_vec(0, 0, WALL_HEIGHT_M + 0.05),
        size=_vec(half, half, 0.05),
        rgba=_rgba(CEILING_RGB),
        contype="0",
        conaffinity="0",
    )
    landmark = scene.landmark
    _sub(
        world,
        "geom",
        name="landmark",
        type="sphere",
        size=_num(landmark.radius),
        pos=_vec(landmark.x, landmark.y, landmark.radius),
        material="landmark",
    )
    for solid in scene.distractors:
        if isinstance(solid, Ball):
            shape = {"type": "sphere", "size": _num(solid.radius), "pos": _vec(solid.x, solid.y, solid.radius)}
        elif isinstance(solid, Cylinder):
            shape = {
                "type": "cylinder",
                "size": _vec(solid.radius, solid.height / 2),
                "pos": _vec(solid.x, solid.y, solid.height / 2),
            }
        else:
            shape = {
                "type": "box",
                "size": _vec(solid.size / 2, solid.size / 2, solid.size / 2),
                "pos": _vec(solid.x, solid.y, solid.size / 2),
                "euler": _vec(0, 0, math.radians(solid.yaw_deg)),
            }
        _sub(world, "geom", name=solid.name, rgba=_rgba(solid.rgb), material="matte", **shape)
    _robot(world, profile)
    _actuators_and_sensors(root, profile)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _robot(world: ET.Element, profile: MujocoProfile) -> None:
    """The robot's bodies, joints and geoms, under ``world``."""
    body, camera = profile.body, profile.camera
    wheels, head = profile.mujoco.base, profile.mujoco.head
    half_l, half_w = body.length_m / 2, body.width_m / 2
    deck_low, deck_high = wheels.ground_clearance_m, body.occluder_height_m
    base = _sub(world, "body", name="base", pos="0 0 0")
    _sub(base, "freejoint", name="base")
    _sub(
        base,
        "geom",
        name="deck",
        type="box",
        size=_vec(half_l, half_w, (deck_high - deck_low) / 2),
        pos=_vec(0, 0, (deck_high + deck_low) / 2),
        mass=_num(wheels.mass_kg),
        rgba=_rgba(BODY_RGB),
    )
    # The bumpers: touch sensors on the deck's front and back halves (a little larger than the deck, so they hold
    # its contacts' points; above the casters' floor contacts).
    for name, sign in (("bumper_front", 1.0), ("bumper_back", -1.0)):
        _sub(
            base,
            "site",
            name=name,
            type="box",
            group=str(SITE_GROUP),
            size=_vec(half_l / 2 + 0.005, half_w + 0.01, (deck_high - deck_low) / 2 + 0.005),
            pos=_vec(sign * (half_l / 2 + 0.005), 0, (deck_high + deck_low) / 2),
        )
    # The mast: from the deck's top to the head's housing, under the pivot (hidden from the robot's own camera).
    mast_top = camera.height_m - 0.035
    _sub(
        base,
        "geom",
        name="mast",
        type="box",
        size=_vec(0.02, 0.02, (mast_top - deck_high) / 2),
        pos=_vec(camera.forward_offset_m, 0, (mast_top + deck_high) / 2),
        mass=_num(wheels.mast_mass_kg),
        rgba=_rgba(BODY_RGB),
        group=str(HIDDEN_GROUP),
        contype="0",
        conaffinity="0",
    )
    caster_x = half_l - wheels.caster_radius_m - 0.01
    for name, x in (("caster_front", caster_x), ("caster_back", -caster_x)):
        _sub(
            base,
            "geom",
            name=name,
            type="sphere",
            size=_num(wheels.caster_radius_m),
            pos=_vec(x, 0, wheels.caster_radius_m),
            mass="0",
            priority="1",
            friction=_vec(wheels.caster_friction, 0.0001, 0.0001),
            rgba="0.2 0.2 0.2 1",
            **FLOOR_ONLY,
        )
    for side, y in (("left", wheels.track_m / 2), ("right", -wheels.track_m / 2)):
        wheel = _sub(base, "body", name=f"wheel_{side}", pos=_vec(0, y, wheels.wheel_radius_m))
        _sub(
            wheel,
            "joint",
            name=f"wheel_{side}",
            type="hinge",
            axis="0 1 0",
            damping=_num(wheels.wheel_damping),
            armature=_num(wheels.wheel_armature),
        )
        # The wheel as it looks and weighs (a cylinder), and as it touches the floor: a sphere of the wheel's radius
        # touching the floor alone, one contact point under the wheel's centre (a crowned tyre's; a rigid
        # cylinder's two rim contacts would scrub in every turn).
        _sub(
            wheel,
            "geom",
            name=f"wheel_{side}_tyre",
            type="cylinder",
            size=_vec(wheels.wheel_radius_m, wheels.wheel_width_m / 2),
            zaxis="0 1 0",
            mass=_num(wheels.wheel_mass_kg),
            rgba="0.1 0.1 0.1 1",
            contype="0",
            conaffinity="0",
        )
        _sub(
            wheel,
            "geom",
            name=f"wheel_{side}",
            type="sphere",
            size=_num(wheels.wheel_radius_m),
            mass="0",
            priority="1",
            friction=_vec(wheels.wheel_friction, 0.005, 0.0001),
            group=str(COLLISION_GROUP),
            **FLOOR_ONLY,
        )
    pan_low, pan_high = (math.radians(v) for v in camera.pan_range_deg)
    tilt_low, tilt_high = (math.radians(v) for v in camera.tilt_range_deg)
    margin = math.radians(2.0)  # the joints' limits lie just beyond the servos' ranges
    pan = _sub(base, "body", name="pan", pos=_vec(camera.forward_offset_m, 0, camera.height_m))
    _sub(
        pan,
        "joint",
        name="pan",
        type="hinge",
        axis="0 0 1",
        range=_vec(pan_low - margin, pan_high + margin),
        damping=_num(head.damping),
        armature=_num(head.armature),
    )
    _sub(
        pan,
        "geom",
        name="pan_housing",
        type="cylinder",
        size="0.03 0.01",
        pos="0 0 -0.025",
        mass=_num(head.pan_mass_kg),
        rgba=_rgba(BODY_RGB),
        group=str(HIDDEN_GROUP),
        contype="0",
        conaffinity="0",
    )
    tilt = _sub(pan, "body", name="tilt")
    # Tilt positive UP turns the optical axis (+x) towards +z: a rotation about -y.
    _sub(
        tilt,
        "joint",
        name="tilt",
        type="hinge",
        axis="0 -1 0",
        range=_vec(tilt_low - margin, tilt_high + margin),
        damping=_num(head.damping),
        armature=_num(head.armature),
    )
    _sub(
        tilt,
        "geom",
        name="camera_housing",
        type="box",
        size="0.025 0.04 0.02",
        mass=_num(head.tilt_mass_kg),
        rgba="0.15 0.15 0.15 1",
        group=str(HIDDEN_GROUP),
        contype="0",
        conaffinity="0",
    )
    # MuJoCo's camera looks along its -z with +x right and +y up in the image: right is the robot's -y, up is +z.
    _sub(tilt, "camera", name="eye", pos="0 0 0", xyaxes="0 -1 0 0 0 1", fovy=_num(camera.vfov_deg))


def _actuators_and_sensors(root: ET.Element, profile: MujocoProfile) -> None:
    camera = profile.camera
    wheels, head = profile.mujoco.base, profile.mujoco.head
    actuator = _sub(root, "actuator")
    for side in ("left", "right"):
        _sub(
            actuator,
            "position",
            name=f"wheel_{side}",
            joint=f"wheel_{side}",
            kp=_num(wheels.wheel_kp),
            kv=_num(wheels.wheel_kv),
            forcerange=_vec(-wheels.wheel_torque_nm, wheels.wheel_torque_nm),
        )
    for axis, (low, high) in (("pan", camera.pan_range_deg), ("tilt", camera.tilt_range_deg)):
        _sub(
            actuator,
            "position",
            name=axis,
            joint=axis,
            kp=_num(head.kp),
            kv=_num(head.kv),
            ctrlrange=_vec(math.radians(low), math.radians(high)),
            forcerange=_vec(-head.torque_nm, head.torque_nm),
        )
    sensor = _sub(root, "sensor")
    _sub(sensor, "jointpos", name="pan", joint="pan")
    _sub(sensor, "jointpos", name="tilt", joint="tilt")
    _sub(sensor, "touch", name="bumper_front", site="bumper_front")
    _sub(sensor, "touch", name="bumper_back", site="bumper_back")
