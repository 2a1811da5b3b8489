"""``CameraGrid-v0``: the camera-control simulator of Muse & Wermter (2009), Fig. 9."""

from __future__ import annotations

from typing import ClassVar

from mac_envs.contract import CAMERA_ACTION_NAMES, PAN_LEFT, PAN_RIGHT, TILT_DOWN, TILT_UP
from mac_envs.grid_env import GridLandmarkEnv, Node

#: The paper's Fig. 9 rules: the change of the landmark's node (dx, dy) per camera action.
CAMERA_RULES: dict[int, Node] = {
    TILT_UP: (0, +1),  # tilting the camera up moves the landmark down in the image: y + 1
    TILT_DOWN: (0, -1),  # tilting the camera down moves the landmark up in the image: y - 1
    PAN_LEFT: (+1, 0),  # panning the camera left moves the landmark right in the image: x + 1
    PAN_RIGHT: (-1, 0),  # panning the camera right moves the landmark left in the image: x - 1
}


class CameraGridEnv(GridLandmarkEnv):
    """
    ## Description

    The camera-control simulator of Muse & Wermter (2009), "Simulated Environment for
    the Two Control Networks" and Fig. 9. The camera image is divided into an
    ``nx x ny`` grid of hidden nodes, and the state is the node that holds the centre
    of the landmark. Each camera move shifts the landmark by exactly one node. The
    task is to bring the landmark to the centre of the image.

    The origin is the **top-left** node, as in the paper (image coordinates): x grows
    to the right, y grows downward.

    ## Action Space

    ``Discrete(4)``, exactly the paper's rules:

    | Num | Action     | Effect on the landmark's node |
    |-----|------------|-------------------------------|
    | 0   | tilt up    | y + 1 (moves down the image)  |
    | 1   | tilt down  | y - 1 (moves up the image)    |
    | 2   | pan left   | x + 1 (moves right)           |
    | 3   | pan right  | x - 1 (moves left)            |

    **Out-of-view rule:** an action that would move the landmark off the grid is
    *not executed*: the state stays and ``info["landmark_lost"]`` is ``True``
    (``False`` after every other step). The paper's learner penalises such actions;
    the environment itself gives no negative reward.

    ## Observation Space

    ``Box(0, 1, (2,), float32)``: the landmark's node normalised to the grid,

    | Num | Observation          | Min | Max |
    |-----|----------------------|-----|-----|
    | 0   | x / (nx - 1)         | 0   | 1   |
    | 1   | y / (ny - 1)         | 0   | 1   |

    ## Rewards

    ``1`` on the step that reaches the goal, ``0`` on every other step.

    The goal is the centre node ``(nx // 2, ny // 2)``. For an even size that is the
    node just right of (or below) the geometric centre: it is the node that holds the
    image's centre pixel ``W / 2`` when a ``W``-pixel image is cut into ``nx`` nodes.
    For example 20x20 has goal (10, 10), 9x7 has goal (4, 3).

    ## Starting State

    A node drawn uniformly from the ``nx * ny - 1`` non-goal nodes with the env's
    ``np_random``, so the same seed gives the same starts.
    ``reset(options={"start": (x, y)})`` fixes the start (any non-goal node), which
    exhaustive evaluation uses. ``options`` must be None or a dict whose only key is
    ``"start"``; anything else raises a ``ValueError`` and leaves the env as it was.
    ``step`` before the first successful ``reset`` raises a ``RuntimeError``.

    ## Episode End

    1. Termination: the landmark is on the goal node.
    2. Truncation: ``max_episode_steps`` steps have passed (default ``4 * (nx + ny)``,
       about eight times the longest shortest path, e.g. 160 for 20x20).

    ## Info

    Every ``reset`` and ``step`` returns ``info`` with ``"node"`` (the integer node
    ``(x, y)``) and ``"landmark_lost"`` (whether the action was not executed). The grid
    and the goal do not change, so they are attributes, ``env.unwrapped.grid`` and
    ``env.unwrapped.goal`` (``VecEnv.get_attr("grid")`` in a VecEnv), not info entries:
    SB3's VecEnvs deep-copy every info dict at every step.

    ## Arguments

    | Argument            | Default        | Meaning                                          |
    |---------------------|----------------|--------------------------------------------------|
    | `grid`              | `(20, 20)`     | `(nx, ny)`, integers >= 3 (paper: 5x5 ... 33x25) |
    |                     |                | and `nx * ny <= 512 * 512` (`MAX_NODES`)         |
    | `max_episode_steps` | `4 * (nx + ny)`| truncation limit (see the note below)            |
    | `render_mode`       | `None`         | `"rgb_array"` (grid picture) or `"ansi"` (text)  |

    The paper's camera sizes are 5x5, 9x7, 10x10, 17x13, 20x20 and 33x25.

    Note: ``gym.make(id, max_episode_steps=N)`` is gymnasium's own argument: it adds a
    ``TimeLimit(N)`` wrapper and does not reach the env, so it can shorten episodes
    but not lengthen them past the env's limit. To lengthen them, construct the class
    (``CameraGridEnv(max_episode_steps=N)``, or ``make_vec_env(CameraGridEnv, env_kwargs=...)``).

    ```python
    import gymnasium as gym
    env = gym.make("mac_envs:CameraGrid-v0", grid=(9, 7))
    ```
    """

    action_names: ClassVar[tuple[str, ...]] = CAMERA_ACTION_NAMES
    axis_names: ClassVar[tuple[str, str]] = ("x", "y")

    def _rule(self, node: Node, action: int) -> Node:
        dx, dy = CAMERA_RULES[action]
        return node[0] + dx, node[1] + dy
