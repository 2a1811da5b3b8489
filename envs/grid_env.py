"""The shared machinery of the paper's two training simulators.

Both simulators of Muse & Wermter (2009) keep track of one integer node on a
``nx x ny`` grid of hidden (place-cell) nodes, move it by one node per action
according to a rule table, and reward reaching a goal node. This module holds
everything they share: argument checking, the lookup tables, the one transition
(:func:`transition`) and the one start rule (:func:`start_index`) that both the env
and the batched :class:`mac_envs.GridVecEnv` use, the out-of-view rule, episode ends,
``info`` and rendering. A subclass supplies only its goal node and its rule table
(:meth:`GridLandmarkEnv._rule`).

Nothing here knows about learners.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mac_envs.contract import N_ACTIONS, grid_scale

Node = tuple[int, int]

#: Pixels per grid node in ``render_mode="rgb_array"``.
CELL_PIXELS = 12

#: The largest grid, in nodes (``nx * ny``), that the simulators accept: 512 x 512.
#: The lookup tables cost about 0.55 kB a node (see :class:`GridTables`), so this bounds them
#: at about 150 MB and about a second to build. The paper's grids (up to 33 x 25 = 825 nodes)
#: and scaling studies to a few hundred nodes a side fit with room to spare.
MAX_NODES = 512 * 512

#: The only key ``reset(options=...)`` accepts.
RESET_OPTIONS = ("start",)

_BACKGROUND = np.array([255, 255, 255], dtype=np.uint8)
_GRID_LINE = np.array([200, 200, 200], dtype=np.uint8)
_GOAL = np.array([60, 170, 60], dtype=np.uint8)
_LANDMARK = np.array([220, 30, 30], dtype=np.uint8)


#: Action types that skip the full validation of :meth:`GridLandmarkEnv._check_action` (a range check remains).
_PLAIN_INT_TYPES = frozenset({int, np.int64, np.int32, np.intp, np.uint8, np.int8, np.int16, np.uint16, np.uint32})


@dataclass(frozen=True)
class Transitions:
    """The lookups :func:`transition` reads, in one representation.

    The same content is held twice (:attr:`GridTables.scalar`, :attr:`GridTables.batched`): as
    Python lists, which one env steps through fastest with Python ints, and as numpy arrays,
    which a batch of envs steps through with index arrays. ``key = index * n_actions + action``.

    :param n_actions: the number of actions.
    :param successor: by key, the index after the action; the same index where the action
        would lose the landmark (the out-of-view rule: such an action is not executed).
    :param landmark_lost: by key, whether the action would lose the landmark.
    :param goal_index: the goal's index.
    :param reward: by index, the reward on arriving there (1 at the goal, else 0).
    :param observations: by index, the observation (float32, shape ``(2,)``).
    """

    n_actions: int
    successor: Sequence[int]
    landmark_lost: Sequence[bool]
    goal_index: int
    reward: Sequence[float]
    observations: Sequence[np.ndarray]


def transition(
    tables: Transitions, index: Any, action: Any, elapsed_steps: Any, max_episode_steps: Any
) -> tuple[Any, Any, Any, Any, Any, Any, Any]:
    """One step of the grid simulators: the rule table, the out-of-view rule, the goal and the time limit.

    The same function steps one env (Python ints, with :attr:`GridTables.scalar`, giving
    Python ``int``/``float``/``bool`` results) and many envs at once (int arrays, with
    :attr:`GridTables.batched`, giving arrays). It is pure: the caller keeps the state.

    :param tables: the simulator's lookups.
    :param index: the current node index (or indices).
    :param action: the action(s), already checked to be in ``0..n_actions-1``.
    :param elapsed_steps: steps taken in the episode before this one.
    :param max_episode_steps: the time limit(s).
    :return: ``(next_index, observation, reward, terminated, truncated, landmark_lost,
        elapsed_steps)``, the observation a fresh array; truncated excludes terminated.
    """
    key = index * tables.n_actions + action
    next_index = tables.successor[key]
    terminated = next_index == tables.goal_index
    elapsed_steps = elapsed_steps + 1
    truncated = (elapsed_steps >= max_episode_steps) & (next_index != tables.goal_index)
    observation = tables.observations[next_index].copy()
    reward, landmark_lost = tables.reward[next_index], tables.landmark_lost[key]
    return next_index, observation, reward, terminated, truncated, landmark_lost, elapsed_steps


def start_index(tables: GridTables, start: int | None, np_random: Callable[[], np.random.Generator]) -> int:
    """The index an episode starts from, for the env and for :class:`mac_envs.GridVecEnv` alike.

    :param tables: the simulator's tables.
    :param start: a fixed start index (from :meth:`GridLandmarkEnv.start_option`), or None.
    :param np_random: returns the env's generator; called only for a random start (so a
        fixed start does not create an unseeded generator).
    :return: ``start``, or an index drawn uniformly from the ``nx * ny - 1`` non-goal nodes.
    """
    if start is not None:
        return start
    # Uniform over the non-goal nodes: draw an index among n - 1 and skip the goal.
    index = int(np_random().integers(len(tables.nodes) - 1))
    return index + (index >= tables.goal_index)


def step_info(node: Node, landmark_lost: bool) -> dict[str, Any]:
    """The ``info`` of every ``reset`` and ``step``: what changes per step, nothing else."""
    return {"node": node, "landmark_lost": landmark_lost}


@dataclass(frozen=True)
class GridTables:
    """A simulator's rules as lookup tables, built once per simulator, grid and goal from its rule table.

    Nodes are numbered row-major with x fastest: node ``(x, y)`` is index ``y * nx + x``.
    Altogether they take about 0.55 kB a node (most of it the Python objects that make one
    env's step fast), hence :data:`MAX_NODES`.

    :param nodes: index -> node ``(x, y)``.
    :param index_of: node -> index (a read-only mapping).
    :param next_index: ``(n_nodes, n_actions)`` int64, the index each action moves the
        landmark to, or ``-1`` where the action would lose it (the out-of-view rule).
    :param observations: ``(n_nodes, 2)`` float32, the observation of every node.
    :param goal_index: the goal's index.
    :param scalar: the lookups of :func:`transition` as Python lists (one env).
    :param batched: the same as numpy arrays (many envs at once).
    """

    nodes: tuple[Node, ...]
    index_of: Mapping[Node, int]
    next_index: np.ndarray
    observations: np.ndarray
    goal_index: int
    scalar: Transitions
    batched: Transitions

    @classmethod
    def build(cls, nodes: tuple[Node, ...], next_index: np.ndarray, observations: np.ndarray, goal: Node) -> GridTables:
        """Derive every table from the rule table ``next_index`` (``-1``: landmark lost)."""
        index_of = MappingProxyType({node: i for i, node in enumerate(nodes)})
        goal_index = index_of[goal]
        n_nodes, n_actions = next_index.shape
        lost = next_index < 0
        successor = np.where(lost, np.arange(n_nodes)[:, None], next_index).ravel()
        reward = np.zeros(n_nodes, dtype=np.float32)
        reward[goal_index] = 1.0
        for array in (next_index, observations, successor, lost, reward):
            array.flags.writeable = False
        scalar_reward = [0.0] * n_nodes
        scalar_reward[goal_index] = 1.0
        return cls(
            nodes=nodes,
            index_of=index_of,
            next_index=next_index,
            observations=observations,
            goal_index=goal_index,
            scalar=Transitions(
                n_actions, successor.tolist(), lost.ravel().tolist(), goal_index, scalar_reward, list(observations)
            ),
            batched=Transitions(n_actions, successor, lost.ravel(), goal_index, reward, observations),
        )

    def __deepcopy__(self, memo: dict) -> GridTables:
        return self  # immutable (read-only arrays and mapping), so copies of an env share it


#: Tables already built, shared by every env of the same simulator (see GridLandmarkEnv.tables_key).
_TABLES: dict[tuple[Any, ...], GridTables] = {}
#: The cache keeps at most this many nodes' tables, dropping the oldest first.
_CACHED_NODES = 2 * MAX_NODES


def _cache(key: tuple[Any, ...], tables: GridTables) -> None:
    _TABLES[key] = tables
    while sum(len(t.nodes) for t in _TABLES.values()) > _CACHED_NODES and len(_TABLES) > 1:
        del _TABLES[next(iter(_TABLES))]


def check_grid(grid: Any) -> Node:
    """Validate a grid size and return it as a pair of Python ints.

    :param grid: ``(nx, ny)``, two integers, each at least 3, with ``nx * ny <= MAX_NODES``.
    :return: ``(nx, ny)``.
    :raises ValueError: if ``grid`` is not two integers ``>= 3``, or has more than
        :data:`MAX_NODES` nodes (its tables would not fit in memory).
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
    nx, ny = int(values[0]), int(values[1])
    if nx * ny > MAX_NODES:
        raise ValueError(
            f"grid {nx}x{ny} has {nx * ny:,} nodes, more than the {MAX_NODES:,} the simulators support "
            f"(their lookup tables take about 0.55 kB a node); expected nx * ny <= {MAX_NODES:,}, e.g. 512x512"
        )
    return nx, ny


def check_max_episode_steps(value: Any) -> int:
    """Validate a time limit: a positive integer, returned as a Python int.

    :raises ValueError: otherwise, naming the value.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"max_episode_steps must be a positive integer, got {value!r}")
    return int(value)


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

    The state is the landmark's node index and the step count; ``step`` and ``render``
    before the first successful ``reset`` raise a ``RuntimeError``, and a ``reset`` with
    bad arguments raises a ``ValueError`` and changes nothing.

    :param grid: ``(nx, ny)`` number of nodes along x and y, each ``>= 3``, at most
        :data:`MAX_NODES` nodes in all.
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
        self.max_episode_steps = check_max_episode_steps(max_episode_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode

        self.observation_space = spaces.Box(low=0.0, high=1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._tables: GridTables | None = None
        self.goal = (self.grid[0] // 2, self.grid[1] // 2)
        self._index: int | None = None  # the state: None until the first successful reset
        self._elapsed_steps = 0
        self._scale = grid_scale(self.grid)

    @property
    def goal(self) -> Node:
        """The goal node. Setting it (subclasses do, in ``__init__``) makes :attr:`tables` follow."""
        return self._goal

    @goal.setter
    def goal(self, node: Node) -> None:
        self._goal = (int(node[0]), int(node[1]))
        self._tables = None

    @property
    def node(self) -> Node | None:
        """The landmark's node ``(x, y)``, or None before the first ``reset``."""
        return None if self._index is None else self.tables.nodes[self._index]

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
            self._tables = _TABLES.get(self.tables_key())
        if self._tables is None:
            nx, ny = self.grid
            nodes = tuple((x, y) for y in range(ny) for x in range(nx))
            next_index = np.full((len(nodes), self.action_space.n), -1, dtype=np.int64)
            for i, node in enumerate(nodes):
                for action in range(self.action_space.n):
                    x, y = self._rule(node, action)
                    if 0 <= x < nx and 0 <= y < ny:
                        next_index[i, action] = y * nx + x
            # Row-major: the same division as normalise, node by node.
            observations = np.array(nodes, dtype=np.float32) / self._scale
            self._tables = GridTables.build(nodes, next_index, observations, self.goal)
            _cache(self.tables_key(), self._tables)
        return self._tables

    def __getstate__(self) -> dict[str, Any]:
        # Pickles and copies leave the tables out (a mappingproxy does not pickle); they come
        # back from the shared cache, or are rebuilt, on first use.
        state = self.__dict__.copy()
        state["_tables"] = None
        return state

    def tables_key(self) -> tuple[Any, ...]:
        """What the tables depend on: the class (its rules), the grid and the goal.

        Two envs with equal keys are the same simulator. A subclass whose :meth:`_rule` reads
        further attributes must add them here.
        """
        return type(self), self.grid, self.goal

    def non_goal_nodes(self) -> list[Node]:
        """Every node but the goal, in row-major order (the exhaustive test set)."""
        nx, ny = self.grid
        return [(x, y) for y in range(ny) for x in range(nx) if (x, y) != self.goal]

    # --------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        start = self.start_option(options)  # checked before anything changes
        super().reset(seed=seed)
        self._index = start_index(self.tables, start, lambda: self.np_random)
        self._elapsed_steps = 0
        return self.tables.observations[self._index].copy(), step_info(self.node, False)

    def step(self, action: Any):
        if type(action) not in _PLAIN_INT_TYPES or not 0 <= action <= 3:
            action = self._check_action(action)
        if self._index is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before step()")
        tables = self.tables
        self._index, observation, reward, terminated, truncated, landmark_lost, self._elapsed_steps = transition(
            tables.scalar, self._index, action, self._elapsed_steps, self.max_episode_steps
        )
        return observation, reward, terminated, truncated, step_info(tables.nodes[self._index], landmark_lost)

    # ------------------------------------------------------------ validation
    def start_option(self, options: Any) -> int | None:
        """Check ``reset``'s ``options`` and return the fixed start's index (None: a random start).

        :param options: None, or a dict whose only key is ``"start"``: a non-goal node
            ``(x, y)``, or None for a random start.
        :raises ValueError: for anything else, naming the value and what was expected.
        """
        if options is None:
            return None
        if not isinstance(options, Mapping):
            raise ValueError(
                f"reset options must be a dict such as {{'start': (x, y)}}, or None; "
                f"got {options!r} ({type(options).__name__})"
            )
        unknown = [key for key in options if key not in RESET_OPTIONS]
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {', '.join(map(repr, unknown))}; the accepted option is 'start' "
                f"(a non-goal node, or None for a random start)"
            )
        start = options.get("start")
        return None if start is None else self.tables.index_of[self._check_start(start)]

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
        return self.render_at(self.node)

    def render_at(self, node: Node | None):
        """What :meth:`render` returns for the landmark at ``node``, in :attr:`render_mode`.

        :class:`mac_envs.GridVecEnv` renders its own state with it.

        :param node: the landmark's node (None, before any reset, is refused).
        :return: an RGB array, a text picture, or None (no render mode).
        """
        if self.render_mode is None:
            return None
        if node is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before render()")
        if self.render_mode == "ansi":
            return self._render_ansi(node)
        return self._render_rgb(node)

    def _render_ansi(self, node: Node) -> str:
        nx, ny = self.grid
        rows = []
        for y in range(ny):
            row = []
            for x in range(nx):
                if (x, y) == node:
                    row.append("L")
                elif (x, y) == self.goal:
                    row.append("G")
                else:
                    row.append(".")
            rows.append(" ".join(row))
        ax, ay = self.axis_names
        header = f"{ax}={node[0]} {ay}={node[1]}  goal={self.goal}  (L landmark, G goal)"
        return header + "\n" + "\n".join(rows) + "\n"

    def _render_rgb(self, node: Node) -> np.ndarray:
        nx, ny = self.grid
        c = CELL_PIXELS
        image = np.empty((ny * c + 1, nx * c + 1, 3), dtype=np.uint8)
        image[:] = _BACKGROUND
        image[::c, :] = _GRID_LINE
        image[:, ::c] = _GRID_LINE

        def fill(at: Node, colour: np.ndarray, margin: int) -> None:
            x, y = at
            image[y * c + 1 + margin : (y + 1) * c - margin, x * c + 1 + margin : (x + 1) * c - margin] = colour

        fill(self.goal, _GOAL, 0)
        fill(node, _LANDMARK, 2)
        return image
