"""The robot interface of the MAC controller, as the MAC layer imports it.

The platform contract is defined once, in :mod:`mac_envs.platform` (the :class:`Robot` protocol, the
:class:`PlatformSpec` a driver fills, :class:`Start`, :data:`RobotFactory`, :class:`GroundTruth`); this
module re-exports it for the MAC layer, so that ``from sb3_mac.mac.robot import Robot`` keeps working.
Read :mod:`mac_envs.platform` for how to write a driver for a real robot.
"""

from __future__ import annotations

from mac_envs.contract import (  # noqa: F401 (re-exported: the action indices the Robot interface takes)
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
from mac_envs.platform import (  # noqa: F401 (re-exported)
    GroundTruth,
    PlatformSpec,
    Robot,
    RobotFactory,
    Start,
    check_robot,
    ground_truth,
)
