"""The shared machinery of the paper's two training simulators.

Both simulators of Muse & Wermter (2009) keep track of one integer node on a
``nx x ny`` grid of hidden (place-cell) nodes, move it by one node per action
according to a rule table, and reward reaching a goal node. This module holds
everything they share: argument checking, seeding and starting states, the
out-of-view rule, episode ends, ``info`` and rendering. A subclass supplies only
its goal node and its rule table (:meth:`GridLandmarkEnv._rule`).

Nothing here knows about learners.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

Node = tuple[int, int]

#: Pixels per grid node in ``render_mode="rgb_array"``.
CELL_PIXELS = 12

_BACKGROUND = np.array([255, 255, 255], dtype=np.uint8)
_GRID_LINE = np.array([200, 200, 200], dtype=np.uint8)
_GOAL = np.array([60, 170, 60], dtype=np.uint8)
_LANDMARK = np.array([220, 30, 30], dtype=np.uint8)


#: Action types that skip the full validation of :meth:`GridLandmarkEnv._check_action` (a range check remains).
_PLAIN_INT_TYPES = frozenset({int, np.int64, np.int32, np.intp, np.uint8, np.int8, np.int16, np.uint16, np.uint32})


@dataclass(frozen=True)
class GridTables:
    """A simulator's rules as lookup tables, built once per simulator, grid and goal from its rule table.

    Nodes are numbered row-major with x fastest: node ``(x, y)`` is index ``y * nx + x``.

    :param nodes: index -> node ``(x, y)``.
    :param index_of: node -> index (a read-only mapping).
    :param next_index: ``(n_nodes, n_actions)`` int64, the index each action moves the
        landmark to, or ``-1`` where the action would lose it (the out-of-view rule).
    :param next_index_lists: the same as nested tuples, for fast scalar stepping.
    :param observations: ``(n_nodes, 2)`` float32, the observation of every node.
    :param goal_index: the goal's index.
    """

    nodes: tuple[Node, ...]
    index_of: Mapping[Node, int]
    next_index: np.ndarray
    next_index_lists: tuple[tuple[int, ...], ...]
    observations: np.ndarray
    goal_index: int

    def __deepcopy__(self, memo: dict) -> GridTables:
        return self  # immutable (read-only arrays and mapping), so copies of an env share it


#: Tables already built, shared by every env of the same simulator (see GridLandmarkEnv._tables_key).
_TABLES: dict[tuple[Any, ...], GridTables] = {}


def check_grid(grid: Any) -> Node:
    """Validate a grid size and return it as a pair of Python ints.

    :param grid: ``(nx, ny)``, two integers, each at least 3.
    :return: ``(nx, ny)``.
    :raises ValueError: if ``grid`` is not two integers ``>= 3``.
    """
    try:
        values = tuple(grid)
    except TypeError:
        raise ValueError(f"grid must be a pair (nx, ny) of integers >= 3, got {grid!r}") from None
    if len(values) != 2:
        raise ValueError(f"grid must be a pair (nx, ny) of integers >= 3, got {grid!r} with {len(values)} entries")
    for name, value in zip(("nx", "ny"), values):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ValueError(f"grid {name} must be an integer >= 3, got {value!r} ({type(value).__name__})")
        if value < 3:
            raise ValueError(f"grid {name} must be an integer >= 3, got {value}")
    return int(values[0]), int(values[1])


def default_max_episode_steps(grid: Node) -> int:
    """The default time limit, ``4 * (nx + ny)``.

    That is about eight times the longest shortest path from any node to the
    centre (``≈ (nx + ny) / 2``): room for an exploring policy to find the goal,
    and short enough that a stuck policy does not waste the step budget.
    """
    nx, ny = grid
    return 4 * (nx + ny)


class GridLandmarkEnv(gym.Env[np.ndarray, np.int64]):
    """Base class: a landmark node on a grid, moved one node per action.

    Subclasses set :attr:`goal` in ``__init__`` (after calling ``super().__init__``)
    and implement :meth:`_rule`. See :class:`mac_envs.CameraGridEnv` for the full
    description of spaces, rewards and episode ends.

    :param grid: ``(nx, ny)`` number of nodes along x and y, each ``>= 3``.
    :param max_episode_steps: truncate after this many steps; default ``4 * (nx + ny)``.
    :param render_mode: ``None``, ``"rgb_array"`` or ``"ansi"``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}
    #: Human-readable action names, indexed by action; subclasses override.
    action_names: ClassVar[tuple[str, ...]] = ()
    #: Axis names of the two node coordinates (for rendering and errors).
    axis_names: ClassVar[tuple[str, str]] = ("x", "y")

    def __init__(
        self,
        grid: tuple[int, int] = (20, 20),
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.grid: Node = check_grid(grid)
        if max_episode_steps is None:
            max_episode_steps = default_max_episode_steps(self.grid)
        if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, numbers.Integral):
            raise ValueError(f"max_episode_steps must be a positive integer, got {max_episode_steps!r}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be a positive integer, got {max_episode_steps}")
        self.max_episode_steps = int(max_episode_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode

        self.observation_space = spaces.Box(low=0.0, high=1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Discrete(4)
        self._tables: GridTables | None = None
        self.goal = (self.grid[0] // 2, self.grid[1] // 2)
        self.node: Node = self.goal
        self._elapsed_steps = 0
        self._scale = np.array([self.grid[0] - 1, self.grid[1] - 1], dtype=np.float32)

    @property
    def goal(self) -> Node:
        """The goal node. Setting it (subclasses do, in ``__init__``) makes :attr:`tables` follow."""
        return self._goal

    @goal.setter
    def goal(self, node: Node) -> None:
        self._goal = (int(node[0]), int(node[1]))
        self._tables = None

    # ------------------------------------------------------------------ rules
    def _rule(self, node: Node, action: int) -> Node:
        """The node the landmark moves to under ``action``; it may lie off the grid."""
        raise NotImplementedError

    def in_grid(self, node: Node) -> bool:
        """Whether ``node`` lies on the grid."""
        return 0 <= node[0] < self.grid[0] and 0 <= node[1] < self.grid[1]

    def normalise(self, node: Node) -> np.ndarray:
        """The observation of a node: ``(x / (nx - 1), y / (ny - 1))`` as float32."""
        return (np.asarray(node, dtype=np.float32) / self._scale).astype(np.float32)

    @property
    def tables(self) -> GridTables:
        """The rules as lookup tables (:class:`GridTables`), built from :meth:`_rule` on first use.

        ``step`` uses them, so a step costs a few lookups; a batched VecEnv
        (:class:`mac_envs.GridVecEnv`) steps many envs at once with them. Setting
        :attr:`goal` rebuilds them (from the cache); the grid and the rules must not change
        after construction.
        """
        if self._tables is None:
            self._tables = _TABLES.get(self._tables_key())
        if self._tables is None:
            nx, ny = self.grid
            nodes = tuple((x, y) for y in range(ny) for x in range(nx))
            index_of = MappingProxyType({node: i for i, node in enumerate(nodes)})
            next_index = np.full((len(nodes), self.action_space.n), -1, dtype=np.int64)
            for i, node in enumerate(nodes):
                for action in range(self.action_space.n):
                    target = self._rule(node, action)
                    if self.in_grid(target):
                        next_index[i, action] = index_of[target]
            observations = np.stack([self.normalise(node) for node in nodes])
            next_index.flags.writeable = False
            observations.flags.writeable = False
            self._tables = GridTables(
                nodes=nodes,
                index_of=index_of,
                next_index=next_index,
                next_index_lists=tuple(tuple(row) for row in next_index.tolist()),
                observations=observations,
                goal_index=index_of[self.goal],
            )
            if len(_TABLES) < 256:  # bounded: one entry per simulator, grid and goal in use
                _TABLES[self._tables_key()] = self._tables
        return self._tables

    def __getstate__(self) -> dict[str, Any]:
        # Pickles and copies leave the tables out (a mappingproxy does not pickle); they come
        # back from the shared cache, or are rebuilt, on first use.
        state = self.__dict__.copy()
        state["_tables"] = None
        return state

    def _tables_key(self) -> tuple[Any, ...]:
        """What the tables depend on: the class (its rules), the grid and the goal.

        A subclass whose :meth:`_rule` reads further attributes must add them here.
        """
        return type(self), self.grid, self.goal

    def non_goal_nodes(self) -> list[Node]:
        """Every node but the goal, in row-major order (the exhaustive test set)."""
        nx, ny = self.grid
        return [(x, y) for y in range(ny) for x in range(nx) if (x, y) != self.goal]

    # --------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = None if options is None else options.get("start")
        if start is None:
            nx, ny = self.grid
            # Uniform over the nx*ny - 1 non-goal nodes: draw an index and skip the goal.
            goal_index = self.goal[1] * nx + self.goal[0]
            index = int(self.np_random.integers(nx * ny - 1))
            index += index >= goal_index
            self.node = (index % nx, index // nx)
        else:
            self.node = self._check_start(start)
        self._elapsed_steps = 0
        return self.normalise(self.node), self._info(landmark_lost=False)

    def step(self, action: Any):
        if type(action) not in _PLAIN_INT_TYPES or not 0 <= action <= 3:
            action = self._check_action(action)
        tables = self.tables
        current = tables.index_of[self.node]
        index = tables.next_index_lists[current][action]  # the rule table
        landmark_lost = index < 0
        if landmark_lost:  # the out-of-view rule: a losing action is not executed
            index = current
        else:
            self.node = tables.nodes[index]
        self._elapsed_steps += 1
        terminated = index == tables.goal_index
        reward = 1.0 if terminated else 0.0
        truncated = not terminated and self._elapsed_steps >= self.max_episode_steps
        return tables.observations[index].copy(), reward, terminated, truncated, self._info(landmark_lost)

    def _info(self, landmark_lost: bool) -> dict[str, Any]:
        return {"node": self.node, "landmark_lost": landmark_lost}

    # ------------------------------------------------------------ validation
    def _check_action(self, action: Any) -> int:
        value = action
        if isinstance(value, np.ndarray) and value.size == 1:
            value = value.reshape(()).item()
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ValueError(f"action must be an integer in 0..3, got {action!r} ({type(action).__name__})")
        if not 0 <= value <= 3:
            raise ValueError(f"action must be an integer in 0..3, got {value}")
        return int(value)

    def _check_start(self, start: Any) -> Node:
        nx, ny = self.grid
        ax, ay = self.axis_names
        valid = f"a node ({ax}, {ay}) with 0 <= {ax} <= {nx - 1}, 0 <= {ay} <= {ny - 1}, not the goal {self.goal}"
        try:
            # Not np.asarray(start): it would coerce (True, 1) to int (1, 1) and defeat the bool check.
            values = tuple(start.tolist() if isinstance(start, np.ndarray) else start)
        except TypeError:
            raise ValueError(f"options['start'] must be {valid}, got {start!r}") from None
        if len(values) != 2 or not all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values):
            raise ValueError(f"options['start'] must be {valid}, got {start!r}")
        node = (int(values[0]), int(values[1]))
        if not self.in_grid(node):
            raise ValueError(f"options['start'] {node} is off the {nx}x{ny} grid; expected {valid}")
        if node == self.goal:
            raise ValueError(f"options['start'] {node} is the goal; expected {valid}")
        return node

    # ------------------------------------------------------------- rendering
    def render(self):
        if self.render_mode == "ansi":
            return self._render_ansi()
        if self.render_mode == "rgb_array":
            return self._render_rgb()
        return None

    def _render_ansi(self) -> str:
        nx, ny = self.grid
        rows = []
        for y in range(ny):
            row = []
            for x in range(nx):
                if (x, y) == self.node:
                    row.append("L")
                elif (x, y) == self.goal:
                    row.append("G")
                else:
                    row.append(".")
            rows.append(" ".join(row))
        ax, ay = self.axis_names
        header = f"{ax}={self.node[0]} {ay}={self.node[1]}  goal={self.goal}  (L landmark, G goal)"
        return header + "\n" + "\n".join(rows) + "\n"

    def _render_rgb(self) -> np.ndarray:
        nx, ny = self.grid
        c = CELL_PIXELS
        image = np.empty((ny * c + 1, nx * c + 1, 3), dtype=np.uint8)
        image[:] = _BACKGROUND
        image[::c, :] = _GRID_LINE
        image[:, ::c] = _GRID_LINE

        def fill(node: Node, colour: np.ndarray, margin: int) -> None:
            x, y = node
            image[y * c + 1 + margin : (y + 1) * c - margin, x * c + 1 + margin : (x + 1) * c - margin] = colour

        fill(self.goal, _GOAL, 0)
        fill(self.node, _LANDMARK, 2)
        return image
