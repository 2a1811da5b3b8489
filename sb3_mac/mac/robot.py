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
