"""The robot interface of the MAC controller: the only thing that differs between robots.

This is the paper's per-robot "main function" layer ("Constraints Placed on the Control
Architecture"): everything above it (recognition, search, the mappings, the coupling, the
trained units) is the same code on every robot. A robot is four operations and a profile.

Writing a driver for a real robot (for example a ROS 2 node)
------------------------------------------------------------
Implement a class with the members of :class:`Robot`; it need not inherit from anything
(``Robot`` is a :class:`typing.Protocol`, checked structurally). Then
``MACController(camera_unit, navigation_unit).run(MyRobot(...))`` drives it.

- ``profile``: a :class:`mac_envs.robots.Profile`, usually ``load_profile("my_robot.yaml")``. The
  MAC layer reads only the camera block (image size, fields of view, pan/tilt ranges and
  step angles and their image shifts ``pixels_per_pan_step`` / ``pixels_per_tilt_step``, which
  a :class:`~mac_envs.robots.Profile` derives from them, slew rate, height), the base block
  (step length, rotation angle, tick) and the landmark's HSV thresholds.
- ``read_image()``: the latest camera frame as an ``(height, width, 3)`` ``uint8`` RGB array,
  row 0 at the top, at ``profile.camera.image_size``. Over ROS 2: the last
  ``sensor_msgs/Image`` converted with ``cv_bridge`` (``desired_encoding="rgb8"``), taken
  *after* the previous command has settled.
- ``read_pan_tilt()``: ``(pan_deg, tilt_deg)`` as the head reports them. ``pan`` 0 is straight
  ahead, positive to the LEFT (counter-clockwise seen from above); ``tilt`` 0 is level,
  positive UP. Over ROS 2: the head's ``sensor_msgs/JointState``.
- ``command_pan_tilt(action)``: one camera action, the grid envs' own indices: ``0`` tilt up,
  ``1`` tilt down, ``2`` pan left, ``3`` pan right, each by ``profile.camera.tilt_step_deg`` /
  ``pan_step_deg``. Block until the move is done. Return ``False`` (and do not move) if the
  move would pass the pan/tilt range.
- ``command_base(action)``: one base motion: ``0`` forward, ``1`` backward (by
  ``profile.base.step_m``), ``2`` rotate left, ``3`` rotate right (by
  ``profile.base.rotate_step_deg``). Block until done. Return ``False`` if refused (a bumper or
  range sensor says the move would collide). Over ROS 2: a ``geometry_msgs/Twist`` for
  ``step / speed`` seconds, or a Nav2 ``DriveOnHeading`` / ``Spin`` action.

Directions matter: tilting up must move the landmark DOWN the image and panning left must
move it RIGHT (Fig. 9); with that, trained units pass their action indices straight through.

A simulated robot, :class:`mac_envs.robots.SimulatedRobot`, implements this interface. It
also has ground-truth members used only to fill the controller's record (``distance_cm()``,
``floor_cm(tilt_deg)``, ``pose``); the controller reads those with ``getattr`` and works
without them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mac_envs.contract import (  # noqa: F401 (re-exported: the action indices are part of the Robot interface)
    BACKWARD,
    BASE_ACTION_NAMES,
    CAMERA_ACTION_NAMES,
    FORWARD,
    PAN_LEFT,
    PAN_RIGHT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    TILT_DOWN,
    TILT_UP,
)


@runtime_checkable
class Robot(Protocol):
    """A robot with a pan/tilt camera and a base, as the MAC controller sees it (see the module docstring)."""

    profile: Any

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
        for name in ("profile", "read_image", "read_pan_tilt", "command_pan_tilt", "command_base")
        if not hasattr(robot, name)
    ]
    if missing:
        raise ValueError(
            f"robot {robot!r} does not implement the Robot interface (sb3_mac.mac.robot.Robot): missing {missing}"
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

    A simulator knows both; a real robot with a tape measure or a motion-capture system may implement them.
    A trial on a robot without them reports n/a, never a number.
    """

    def distance_cm(self) -> float:
        """The distance (cm) from the robot's front edge to the landmark's near surface (0 at contact)."""
        ...

    def in_contact(self) -> bool:
        """Whether the robot's body touches the landmark."""
        ...


def ground_truth(robot: Any) -> GroundTruth | None:
    """``robot`` as a :class:`GroundTruth` if it implements one, else None."""
    return robot if isinstance(robot, GroundTruth) else None
