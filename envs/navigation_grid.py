"""``NavigationGrid-v0``: the navigation simulator of Muse & Wermter (2009), Table 2."""

from __future__ import annotations

import numbers
from typing import ClassVar

from mac_envs.contract import BACKWARD, BASE_ACTION_NAMES, FORWARD, ROTATE_LEFT, ROTATE_RIGHT
from mac_envs.grid_env import GridLandmarkEnv, Node

# The camera's tracking moves in Table 2, as changes of the (pan, tilt) node (not camera action indices).
PAN_LEFT_MOVE: Node = (-1, 0)
PAN_RIGHT_MOVE: Node = (+1, 0)
TILT_DOWN_MOVE: Node = (0, +1)
TILT_UP_MOVE: Node = (0, -1)

LEFT, AHEAD, RIGHT = "left", "ahead", "right"

#: The paper's Table 2: the camera move that keeps the landmark centred, per robot
#: action and relative location of the landmark.
NAVIGATION_RULES: dict[int, dict[str, Node]] = {
    FORWARD: {LEFT: PAN_LEFT_MOVE, AHEAD: TILT_DOWN_MOVE, RIGHT: PAN_RIGHT_MOVE},
    BACKWARD: {LEFT: PAN_RIGHT_MOVE, AHEAD: TILT_UP_MOVE, RIGHT: PAN_LEFT_MOVE},
    ROTATE_LEFT: {LEFT: PAN_RIGHT_MOVE, AHEAD: PAN_RIGHT_MOVE, RIGHT: PAN_RIGHT_MOVE},
    ROTATE_RIGHT: {LEFT: PAN_LEFT_MOVE, AHEAD: PAN_LEFT_MOVE, RIGHT: PAN_LEFT_MOVE},
}


class NavigationGridEnv(GridLandmarkEnv):
    """
    ## Description

    The navigation simulator of Muse & Wermter (2009), Fig. 10-11 and Table 2. The
    robot's camera keeps the landmark centred in its image (that is the camera unit's
    job), so the camera's ``(pan, tilt)`` orientation tells the robot where the
    landmark is. The state is that orientation, as a node of an ``nx x ny`` grid over
    the pan and tilt ranges. Each robot move changes the orientation by one node,
    following Table 2. The task is to bring the landmark to the robot's base: camera
    pointing straight ahead and looking down (Fig. 4b).

    Index directions (ours to define; the paper gives none):

    - **pan** node ``p`` in ``0..nx-1``: ``0`` is the camera panned fully left,
      ``nx - 1`` fully right, and the centre column ``nx // 2`` is straight ahead.
      "Pan left" is ``p - 1``, "pan right" is ``p + 1``. The landmark lies to the
      robot's **left** when ``p < nx // 2``, **ahead** when ``p == nx // 2`` and
      **right** when ``p > nx // 2``.
    - **tilt** node ``t`` in ``0..ny-1``: ``0`` is the camera tilted fully up (the
      landmark far away), ``ny - 1`` fully down. "Tilt down" is ``t + 1``, "tilt up"
      is ``t - 1``.

    ## Action Space

    ``Discrete(4)``. The effect is Table 2, exactly:

    | Num | Action       | landmark left        | landmark ahead       | landmark right       |
    |-----|--------------|----------------------|----------------------|----------------------|
    | 0   | forward      | pan left (p - 1)     | tilt down (t + 1)    | pan right (p + 1)    |
    | 1   | backward     | pan right (p + 1)    | tilt up (t - 1)      | pan left (p - 1)     |
    | 2   | rotate left  | pan right (p + 1)    | pan right (p + 1)    | pan right (p + 1)    |
    | 3   | rotate right | pan left (p - 1)     | pan left (p - 1)     | pan left (p - 1)     |

    **Out-of-range rule** (as in ``CameraGrid-v0``): an action that would take the
    orientation past the grid is *not executed*, the state stays and
    ``info["landmark_lost"]`` is ``True``.

    ## Observation Space

    ``Box(0, 1, (2,), float32)``:

    | Num | Observation     | Min | Max |
    |-----|-----------------|-----|-----|
    | 0   | p / (nx - 1)    | 0   | 1   |
    | 1   | t / (ny - 1)    | 0   | 1   |

    ## Rewards

    ``1`` on the step that reaches the goal ``(nx // 2, goal_tilt)``, else ``0``.
    ``goal_tilt`` is the tilt row meaning "camera looking down, landmark at the
    robot's base"; by default the last row ``ny - 1``, the camera's lowest tilt. With
    a smaller ``goal_tilt``, the rows beyond it mean the robot is *too close*, and
    backward (tilt up) is the right move there, as the paper notes.

    ## Starting State

    A uniformly random non-goal node from the env's ``np_random``;
    ``reset(options={"start": (p, t)})`` fixes it; other options are refused, as in
    ``CameraGrid-v0``.

    ## Episode End

    1. Termination: the orientation is the goal node.
    2. Truncation: after ``max_episode_steps`` steps (default ``4 * (nx + ny)``).

    ## Info

    ``"node"`` (the integer ``(p, t)``) and ``"landmark_lost"``. The grid and the goal
    do not change, so they are attributes, ``env.unwrapped.grid`` and ``env.unwrapped.goal``
    (``VecEnv.get_attr("goal")`` in a VecEnv), not info entries.

    ## Arguments

    | Argument            | Default        | Meaning                                          |
    |---------------------|----------------|--------------------------------------------------|
    | `grid`              | `(21, 21)`     | `(nx, ny)` pan x tilt nodes, integers >= 3,      |
    |                     |                | and `nx * ny <= 512 * 512` (`MAX_NODES`)         |
    | `goal_tilt`         | `ny - 1`       | the tilt row of the goal, in `0..ny-1`           |
    | `max_episode_steps` | `4 * (nx + ny)`| truncation limit                                 |
    | `render_mode`       | `None`         | `"rgb_array"` or `"ansi"`                        |

    The paper's navigation sizes are 5x5, 9x7, 11x11, 17x13, 21x21 and 33x25.
    ``max_episode_steps`` behaves as in ``CameraGrid-v0`` (see its note on ``gym.make``).
    """

    action_names: ClassVar[tuple[str, ...]] = BASE_ACTION_NAMES
    axis_names: ClassVar[tuple[str, str]] = ("pan", "tilt")

    def __init__(
        self,
        grid: tuple[int, int] = (21, 21),
        goal_tilt: int | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(grid=grid, max_episode_steps=max_episode_steps, render_mode=render_mode)
        nx, ny = self.grid
        if goal_tilt is None:
            goal_tilt = ny - 1
        if isinstance(goal_tilt, bool) or not isinstance(goal_tilt, numbers.Integral) or not 0 <= goal_tilt < ny:
            raise ValueError(f"goal_tilt must be an integer tilt row in 0..{ny - 1}, got {goal_tilt!r}")
        self.goal_tilt = int(goal_tilt)
        self.goal = (nx // 2, self.goal_tilt)

    def landmark_side(self, node: Node) -> str:
        """Where the landmark lies relative to the robot: ``"left"``, ``"ahead"`` or ``"right"``."""
        centre = self.grid[0] // 2
        if node[0] < centre:
            return LEFT
        if node[0] > centre:
            return RIGHT
        return AHEAD

    def _rule(self, node: Node, action: int) -> Node:
        dp, dt = NAVIGATION_RULES[action][self.landmark_side(node)]
        return node[0] + dp, node[1] + dt
