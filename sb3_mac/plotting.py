"""sb3-mac's pictures: value and policy maps of a unit on its grid, and learning curves.

This is the one plotting module of the project: FosterAC's TensorBoard image, the
``python -m sb3_mac.plots value_map`` command and the comparison, robot and
reproduction scripts all draw through it.

- :func:`policy_map` reads what a model does on every node of a ``mac_envs`` grid env
  (its value estimate, its greedy action, the node that action leads to, and whether the
  action would lose the landmark), :func:`draw_policy_map` draws it, and
  :func:`policy_map_image` does both and returns an RGB array for TensorBoard.
- :func:`plot_learning_curves` draws the exhaustive error and success rate of several
  learners over env steps: each run, and the IQM over runs with its 95% band (a :class:`Band`).
- :func:`plot_performance_profiles` draws the fraction of runs solved within each env-step count, and
  :func:`plot_scaling` a measure against the grid size on log-log axes.
- :func:`plot_trajectories`, :func:`frame_strip` and :func:`frame_grid` draw robot runs and camera frames, and
  :func:`plot_grouped_bars` the paper's bar charts beside ours.

One style for every picture (:func:`learner_styles`, :func:`learner_panels`, :func:`save_figure`): legends
outside the axes; every file saved with ``bbox_inches="tight"``, so no title, label or legend is clipped; one
colour and line style per learner, given by its name (:func:`learner_style`: the same in every figure), FosterAC's
strong and thick, the baselines' muted and far from FosterAC's; above
:data:`MAX_CURVES` learners, one panel per learner family, each baseline family beside FosterAC's reference
curve on shared axes; panels that set ours beside the paper's share their y-axis; a zero bar is labelled "0",
and a floor is a line, not a bar.

Plotting takes plain data: the aggregates and their CIs are computed by the caller
(:mod:`sb3_mac.experiments.curves` computes the bands with rliable), and this module imports nothing of
``sb3_mac.experiments``.

Figures are :class:`matplotlib.figure.Figure` objects on the Agg canvas, never pyplot's
global state, so drawing works on machines without a display and from any thread.
"""

from __future__ import annotations

import math
import re
import textwrap
import time
import weakref
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.quiver import Quiver
from matplotlib.ticker import MaxNLocator

#: One colour per action, in action order (colour-blind safe; red is kept for lost-landmark marks).
ACTION_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7")
#: The markers of learners (:data:`LEARNER_STYLES`), one on every few points of a curve.
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
#: The mark of a node whose greedy action would lose the landmark.
LOST_COLOUR = "#D55E00"
#: The smallest side of a grid cell in a policy map, in pixels.
MIN_CELL_PIXELS = 12
#: The side of a map panel's longer edge, in pixels, when the grid is small enough.
PANEL_PIXELS = 320
#: Dots per inch of every figure (so sizes in pixels are ``inches * DPI``).
DPI = 100
#: The log colour scale of a value map spans at most this many decades below its largest value.
VALUE_DECADES = 6
#: The colour of nodes whose value is at or below the scale's floor (including every value <= 0).
BELOW_FLOOR_COLOUR = "#BBBBBB"

# Every palette below is colour-blind safe (Okabe-Ito's and Paul Tol's colours) and spread out: within a palette,
# and between FosterAC's colours and the baselines', no two colours are closer than tests/test_plotting_style.py
# states (a CIELAB distance, for normal vision and for simulated deuteranopia and protanopia).
#: FosterAC's learners (highlighted): Okabe-Ito's blue and vermillion, thick lines, drawn on top.
HIGHLIGHT_COLOURS = ("#0072B2", "#D55E00")
#: The baselines (muted): five of Paul Tol's colours, none near FosterAC's (no blue, no orange): green, wine and
#: indigo of his "muted" scheme, yellow of "bright", light red of "medium contrast"; thinner lines, drawn below.
MUTED_COLOURS = ("#117733", "#882255", "#332288", "#CCBB44", "#EE99AA")
#: Line styles: a learner's row and env pick one (:func:`learner_style`); robot runs cycle them with their colours.
LINE_STYLES: tuple[Any, ...] = ("-", "--", "-.", ":", (0, (4, 1.5, 1, 1.5, 1, 1.5)), (0, (8, 3)))
#: Each learner's place in the style, by name: ``(its colour, the first of its line styles, its marker)``. A
#: learner's row (``defaults``, ``tuned``, ``shipped``) takes the next line styles from that first one, and a
#: navigation env three further on. The deep baselines and the tabular learners share the five muted colours, the
#: tabular learners from the fourth line style on, so that no two learners of a figure share colour and line style;
#: the members of a family (:func:`learner_family`, one panel) have colours of their own.
LEARNER_STYLES: dict[str, tuple[str, int, str]] = {
    "foster_ac": (HIGHLIGHT_COLOURS[0], 0, "o"),
    "foster_ac_winner": (HIGHLIGHT_COLOURS[0], 0, "o"),
    "foster_ac_population": (HIGHLIGHT_COLOURS[1], 0, "s"),
    # FosterAC with planning (its own family's panel): the two colours again, from the fourth line style on
    "foster_ac_planning_10": (HIGHLIGHT_COLOURS[0], 3, "^"),
    "foster_ac_planning_100": (HIGHLIGHT_COLOURS[1], 3, "v"),
    "ppo": (MUTED_COLOURS[0], 0, "^"),
    "a2c": (MUTED_COLOURS[1], 0, "D"),
    "dqn": (MUTED_COLOURS[2], 0, "v"),
    "ppo_placecells": (MUTED_COLOURS[3], 0, "P"),
    "dqn_placecells": (MUTED_COLOURS[4], 0, "X"),
    "q_learning": (MUTED_COLOURS[0], 3, "v"),
    "q_lambda": (MUTED_COLOURS[1], 3, "P"),
    "dyna_q_10": (MUTED_COLOURS[2], 3, "^"),
    "dyna_q_100": (MUTED_COLOURS[4], 3, "D"),
    "rmax": (MUTED_COLOURS[3], 3, "X"),
}
#: The line style a row adds to its learner's first one (another row: one of the three, by name).
ROW_LINE_STYLES = {"": 0, "defaults": 0, "tuned": 1, "shipped": 2}
#: At most this many learners share a panel; more are drawn one panel per learner family (:func:`learner_panels`).
MAX_CURVES = 6
#: Legends: small, frameless, always outside the axes.
LEGEND_STYLE: dict[str, Any] = {"fontsize": 8, "frameon": False}
#: Titles wrap at this many characters an inch of figure width, at 10 points (:func:`wrapped_title`).
TITLE_CHARS_PER_INCH = 12

#: Axis labels for the envs' coordinate names (``env.axis_names``), in the env's own terms.
AXIS_LABELS: dict[tuple[str, str], tuple[str, str]] = {
    ("x", "y"): ("landmark x in the image (node, 0 = left)", "landmark y in the image (node, 0 = top)"),
    ("pan", "tilt"): ("camera pan (node, 0 = fully left)", "camera tilt (node, 0 = fully up)"),
}


# ---------------------------------------------------------------------------------------------- the shared style
@dataclass(frozen=True)
class LearnerStyle:
    """How one learner is drawn: its colour, line style and marker, and whether it is highlighted (FosterAC).

    :param colour: a matplotlib colour.
    :param linestyle: a matplotlib line style.
    :param marker: a matplotlib marker.
    :param linewidth: the aggregate line's width (points).
    :param zorder: the drawing order (FosterAC's on top).
    :param highlighted: whether it is one of FosterAC's learners.
    """

    colour: str
    linestyle: Any
    marker: str
    linewidth: float
    zorder: float
    highlighted: bool

    def line(self) -> dict[str, Any]:
        """The keyword arguments of ``Axes.plot`` for this learner's aggregate line."""
        return {"color": self.colour, "linestyle": self.linestyle, "linewidth": self.linewidth, "zorder": self.zorder}


def is_highlighted(learner: str) -> bool:
    """Whether ``learner`` (a name or label, e.g. ``"foster_ac_winner:defaults"``) is FosterAC's: drawn highlighted."""
    return learner.strip().lower().replace(" ", "_").startswith(("foster_ac", "fosterac"))


def learner_family(learner: str) -> str:
    """The family of a learner name or label, the panel it goes to: ``"FosterAC"`` for FosterAC's learners
    (``"FosterAC planning"`` for those with planning, beyond the paper), else the algorithm before any ``_variant``,
    ``:row`` or `` env`` suffix, upper-cased (``"ppo_placecells:tuned"`` -> ``"PPO"``)."""
    if is_highlighted(learner):
        return "FosterAC planning" if "planning" in learner.lower() else "FosterAC"
    name = learner.strip().split(":")[0].split()[0] if learner.strip() else learner
    return name.split("_")[0].upper()


def _stable_hash(text: str) -> int:
    """A hash of ``text`` that is the same in every process (``hash()`` of a str is salted per process)."""
    return zlib.crc32(text.encode())


def learner_parts(learner: str) -> tuple[str, str, str]:
    """A learner name or label split into ``(learner, row, env)``, lower-cased: ``"ppo:tuned CameraGrid-v0"`` ->
    ``("ppo", "tuned", "cameragrid-v0")``; a part that is absent is ``""``."""
    name, _, env = learner.strip().lower().partition(" ")
    name, _, row = name.partition(":")
    return name, row, env.strip()


def learner_style(learner: str) -> LearnerStyle:
    """How ``learner`` (a name or label) is drawn, a function of its name alone, so the same in every figure.

    Its colour and marker are its learner's (:data:`LEARNER_STYLES`; a learner not listed there takes one of the
    palette's by a hash of its name), FosterAC's (:func:`is_highlighted`) from :data:`HIGHLIGHT_COLOURS` with thick
    lines drawn on top, a baseline's from :data:`MUTED_COLOURS` with thinner lines drawn below. Its line style is
    its learner's first one moved on by its row (:data:`ROW_LINE_STYLES`) and, for a navigation env, three more.
    """
    name, row, env = learner_parts(learner)
    strong = is_highlighted(learner)
    known = LEARNER_STYLES.get(name)
    if known is None:
        colours, key = HIGHLIGHT_COLOURS if strong else MUTED_COLOURS, _stable_hash(name)
        known = (colours[key % len(colours)], 3 * (key // 7 % 2), MARKERS[key % len(MARKERS)])
    colour, first, marker = known
    step = ROW_LINE_STYLES.get(row, _stable_hash(row) % 3) + (3 if "navigation" in env else 0)
    dash = (first + step) % len(LINE_STYLES)
    return LearnerStyle(
        colour=colour,
        linestyle=LINE_STYLES[dash],
        marker=marker,
        linewidth=2.6 if strong else 1.4,
        zorder=(6.0 if strong else 3.0) - 0.01 * dash,
        highlighted=strong,
    )


def learner_styles(learners: Sequence[str]) -> dict[str, LearnerStyle]:
    """One style per learner of a figure, each its :func:`learner_style` (the same in every figure), distinct
    within the figure: where two learners would share colour and line style (two names that are not in
    :data:`LEARNER_STYLES` and hash alike, say), the later in alphabetical order takes the next free line style of
    its colour, then of the palette's next colours, so that the outcome does not depend on the list's order.

    :param learners: the learners, in drawing order (duplicates are drawn once).
    :return: learner -> its :class:`LearnerStyle`.
    """
    styles: dict[str, LearnerStyle] = {}
    taken: set[tuple[str, int]] = set()
    for learner in sorted(dict.fromkeys(learners)):
        style = learner_style(learner)
        colours = HIGHLIGHT_COLOURS if style.highlighted else MUTED_COLOURS
        start = colours.index(style.colour) if style.colour in colours else 0
        dash = LINE_STYLES.index(style.linestyle)
        free = [
            (colours[(start + c) % len(colours)], (dash + d) % len(LINE_STYLES))
            for c in range(len(colours))
            for d in range(len(LINE_STYLES))
            if (colours[(start + c) % len(colours)], (dash + d) % len(LINE_STYLES)) not in taken
        ]
        if free and free[0] != (style.colour, dash):
            colour, dash = free[0]
            style = replace(style, colour=colour, linestyle=LINE_STYLES[dash])
        taken.add((style.colour, dash))
        styles[learner] = style
    return {learner: styles[learner] for learner in dict.fromkeys(learners)}


def reference_learners(learners: Sequence[str]) -> list[str]:
    """The learners every baseline family's panel shows beside its own (:func:`learner_panels`' default): the
    first FosterAC learner, with every label that begins with its first word (its other envs, e.g.
    ``"foster_ac_winner:defaults CameraGrid-v0"`` and ``"... NavigationGrid-v0"``); none without FosterAC."""
    strong = [learner for learner in learners if is_highlighted(learner)]
    if not strong:
        return []
    first = strong[0].split()[0]
    return [learner for learner in strong if learner.split()[0] == first]


def learner_panels(learners: Sequence[str], references: Sequence[str] | None = None) -> list[tuple[str, list[str]]]:
    """How a figure of ``learners`` is split into panels: one panel (title ``""``) for up to :data:`MAX_CURVES`
    learners; above that one per learner family (:func:`learner_family`, in order of first appearance), each
    baseline family's panel with the ``references`` drawn beside its own learners, for comparison; FosterAC's
    panel first.

    :param learners: the learners, in drawing order.
    :param references: the learners shown in every baseline panel; default :func:`reference_learners`.
    :return: ``(panel title, its learners)`` per panel.
    :raises ValueError: if a reference is not one of ``learners``.
    """
    learners = list(dict.fromkeys(learners))
    if len(learners) <= MAX_CURVES:
        return [("", learners)]
    references = reference_learners(learners) if references is None else list(references)
    unknown = [r for r in references if r not in learners]
    if unknown:
        raise ValueError(f"references {unknown} are not among the learners {learners}")
    families: dict[str, list[str]] = {"FosterAC": []}  # FosterAC's panel first
    for learner in learners:
        families.setdefault(learner_family(learner), []).append(learner)
    if not families["FosterAC"]:
        del families["FosterAC"]
    panels = []
    for family, members in families.items():
        shown = members if family == "FosterAC" else [*[r for r in references if r not in members], *members]
        beside = ", ".join(dict.fromkeys(r.split()[0] for r in references))
        title = family if family == "FosterAC" or not references else f"{family}, beside {beside}"
        panels.append((title, shown))
    return panels


def unique_legend(handles: Sequence[Any], labels: Sequence[str]) -> tuple[list[Any], list[str]]:
    """The legend entries with each label once (its first handle), in order."""
    seen: dict[str, Any] = {}
    for handle, label in zip(handles, labels):
        if label and not label.startswith("_"):
            seen.setdefault(label, handle)
    return list(seen.values()), list(seen)


def legend_right(ax: Any, handles: Sequence[Any] | None = None, labels: Sequence[str] | None = None, **kwargs) -> Any:
    """The axes' legend (or the given entries), outside the axes at their right, labels unique."""
    if handles is None or labels is None:
        handles, labels = ax.get_legend_handles_labels()
    handles, labels = unique_legend(handles, labels)
    style = {**LEGEND_STYLE, **kwargs}
    return ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **style)


def counted(count: int, noun: str) -> str:
    """``count`` and ``noun``, plural unless one: ``"1 run"``, ``"3 runs"``, ``"0 nodes"``."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def wrapped_title(title: str, width_inches: float, fontsize: float = 10) -> str:
    """``title`` wrapped to ``width_inches`` at ``fontsize`` points (:data:`TITLE_CHARS_PER_INCH` characters an
    inch at 10 points), so that it is never wider than its figure or panel."""
    width = max(20, int(width_inches * TITLE_CHARS_PER_INCH * 10 / fontsize))
    return "\n".join(textwrap.fill(line, width, break_on_hyphens=False) for line in title.splitlines())


# ---------------------------------------------------------------------------------------------- policy maps
@dataclass(frozen=True)
class PolicyMap:
    """What a model does on every node of a grid env; arrays are ``(ny, nx)`` (row ``y``, column ``x``).

    :param grid: ``(nx, ny)``.
    :param goal: the goal node ``(x, y)``.
    :param action_names: the env's action names, indexed by action.
    :param axis_labels: labels of the x and y axes, in the env's terms.
    :param actions: the greedy action of every node (``model.predict(obs, deterministic=True)``);
        ``-1`` at the goal, where the episode ends and no action is taken.
    :param moves: ``(ny, nx, 2)``, the change ``(dx, dy)`` of the node under the greedy action,
        from the env's rule table (``tables.next_index``); ``(0, 0)`` at the goal and where
        the action would lose the landmark.
    :param lost: whether the greedy action would lose the landmark (and so is not executed).
    :param values: the model's value estimate of every node, NaN at the goal (a terminal
        state, whose value no learner trains); None when the model has no value function.
    :param value_label: what :attr:`values` are, e.g. ``"critic C(p)"``.
    """

    grid: tuple[int, int]
    goal: tuple[int, int]
    action_names: tuple[str, ...]
    axis_labels: tuple[str, str]
    actions: np.ndarray
    moves: np.ndarray
    lost: np.ndarray
    values: np.ndarray | None
    value_label: str = ""


def _grid_env(env: Any) -> tuple[Any, Any]:
    """The unwrapped grid env behind ``env`` (a gym env, wrapped or not, or a VecEnv) and its VecNormalize."""
    from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

    normaliser = None
    if isinstance(env, VecEnv):
        layer = env
        while isinstance(layer, VecEnvWrapper):
            if isinstance(layer, VecNormalize) and normaliser is None:
                normaliser = layer
            layer = layer.venv
        env = env.get_attr("unwrapped", indices=[0])[0]
    unwrapped = getattr(env, "unwrapped", env)
    missing = [name for name in ("grid", "goal", "tables", "action_names") if not hasattr(unwrapped, name)]
    if missing:
        raise ValueError(
            f"policy maps are drawn on a mac_envs grid env (CameraGrid-v0, NavigationGrid-v0, with grid, goal, "
            f"tables and action_names), got {type(unwrapped).__name__}, which has no {', '.join(missing)}"
        )
    return unwrapped, normaliser


def is_grid_env(env: Any) -> bool:
    """Whether :func:`policy_map` can draw on ``env`` (a ``mac_envs`` grid env, wrapped or in a VecEnv)."""
    try:
        _grid_env(env)
    except (ValueError, AttributeError):
        return False
    return True


def value_estimates(model: Any, observations: np.ndarray) -> tuple[np.ndarray, str] | None:
    """The model's value estimate of each observation, and what it is; None if it has no value function.

    - an actor-critic (SB3's PPO/A2C, FosterAC): ``policy.predict_values``;
    - a Q-learner (DQN): the largest action value, ``max_a Q(p, a)`` from ``policy.q_net``.

    :param model: an SB3 model (anything with a ``policy`` that has ``obs_to_tensor``).
    :param observations: ``(n, obs_dim)`` observations as the model sees them.
    :return: ``(values (n,), label)`` or None.
    """
    import torch as th

    policy = getattr(model, "policy", None)
    if policy is None or not hasattr(policy, "obs_to_tensor"):
        return None
    obs, _ = policy.obs_to_tensor(observations)
    with th.no_grad():
        if hasattr(policy, "predict_values"):
            values, label = policy.predict_values(obs), "critic C(p)"
        elif hasattr(policy, "q_net"):
            values, label = policy.q_net(obs).max(dim=1).values, "max over actions of Q(p, a)"
        else:
            return None
    return values.detach().cpu().numpy().reshape(-1).astype(np.float64), label


def policy_map(model: Any, env: Any) -> PolicyMap:
    """Read a model's greedy action and value on every node of a grid env.

    :param model: anything with SB3's ``predict(obs, deterministic=True)`` (FosterAC, PPO,
        A2C, DQN, ...); its value function is read where it has one (:func:`value_estimates`).
    :param env: a ``mac_envs`` grid env (wrapped or not) or a VecEnv of them (a model's
        ``get_env()``); under a ``VecNormalize`` the observations are normalised as in training.
    :return: the map.
    :raises ValueError: if ``env`` is not a grid env, or the model's actions are not the env's.
    """
    grid_env, normaliser = _grid_env(env)
    tables = grid_env.tables
    nx, ny = grid_env.grid
    observations = np.asarray(tables.observations, dtype=np.float32)
    if normaliser is not None:
        observations = normaliser.normalize_obs(observations).astype(np.float32)
    actions, _ = model.predict(observations, deterministic=True)
    actions = np.asarray(actions).reshape(-1).astype(np.int64)
    n_actions = tables.next_index.shape[1]
    if len(actions) != len(tables.nodes) or actions.min() < 0 or actions.max() >= n_actions:
        raise ValueError(
            f"the model's greedy actions must be one action in 0..{n_actions - 1} per node of the "
            f"{nx}x{ny} grid, got {actions.tolist()[:10]}... ({len(actions)} actions for {len(tables.nodes)} nodes)"
        )
    nodes = np.asarray(tables.nodes, dtype=np.int64)  # (n, 2): (x, y), row-major with x fastest
    target = tables.next_index[np.arange(len(nodes)), actions]
    lost = target < 0
    moves = np.where(lost[:, None], 0, nodes[np.maximum(target, 0)] - nodes)
    goal = tables.goal_index
    actions[goal], moves[goal], lost[goal] = -1, 0, False
    estimate = value_estimates(model, observations)
    values, label = (None, "") if estimate is None else estimate
    if values is not None:
        values[goal] = np.nan
        values = values.reshape(ny, nx)
    axis_names = tuple(getattr(grid_env, "axis_names", ("x", "y")))
    axis_labels = tuple(getattr(grid_env, "axis_labels", None) or AXIS_LABELS.get(axis_names, axis_names))
    return PolicyMap(
        grid=(nx, ny),
        goal=tuple(grid_env.goal),
        action_names=tuple(grid_env.action_names),
        axis_labels=axis_labels,
        actions=actions.reshape(ny, nx),
        moves=moves.reshape(ny, nx, 2),
        lost=lost.reshape(ny, nx),
        values=values,
        value_label=label,
    )


def value_scale(values: np.ndarray) -> LogNorm:
    """The log colour scale of a value map: from the floor to the largest value.

    The floor is the smallest positive value, but at least ``max / 10**VALUE_DECADES``;
    values below it, and every value <= 0, take :data:`BELOW_FLOOR_COLOUR` (:func:`below_scale`).
    With no positive value at all the scale is ``[1e-6, 1]``, and every node is below it.
    """
    finite = values[np.isfinite(values)]
    positive = finite[finite > 0]
    if len(positive) == 0:
        return LogNorm(vmin=10.0**-VALUE_DECADES, vmax=1.0)
    top = float(positive.max())
    floor = max(float(positive.min()), top * 10.0**-VALUE_DECADES)
    if floor >= top:  # one positive value: a decade below it
        floor = top / 10.0
    return LogNorm(vmin=floor, vmax=top)


def below_scale(values: np.ndarray, norm: LogNorm) -> np.ndarray:
    """Which nodes are drawn grey: a finite value <= 0 or below the scale's floor."""
    finite = np.isfinite(values)
    return finite & ((values <= 0) | (values < norm.vmin))


def floor_text(values: np.ndarray, norm: LogNorm) -> str:
    """How a value map's colour bar states its floor: ``"<= 0"`` or ``"< 1e-06"``."""
    below_floor = np.isfinite(values) & (values > 0) & (values < norm.vmin)
    return f"< {norm.vmin:.2g}" if below_floor.any() else "<= 0"


def _panel_layout(grid: tuple[int, int], panels: int) -> tuple[float, float, list[tuple[float, float, float, float]]]:
    """Figure size in pixels and each panel's (left, bottom, width, height) in pixels."""
    nx, ny = grid
    cell = max(MIN_CELL_PIXELS, PANEL_PIXELS // max(nx, ny))
    width, height = nx * cell, ny * cell
    left, bottom, top = 75, 55, 70
    colour_bar, legend = 150, 250  # room right of the value panel (its colour bar) and of the policy panel
    boxes = []
    x = left
    for panel in range(panels):
        boxes.append((x, bottom, width, height))
        x += width + (colour_bar if panel < panels - 1 else legend) + (left if panel < panels - 1 else 0)
    return x, bottom + height + top, boxes


def _setup_map_axes(ax: Any, pmap: PolicyMap) -> None:
    nx, ny = pmap.grid
    ax.set_xlim(-0.5, nx - 0.5)
    ax.set_ylim(ny - 0.5, -0.5)  # row 0 at the top: image coordinates (camera), tilt 0 = fully up (navigation)
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, nbins=min(nx, 8)))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=min(ny, 8)))
    ax.set_xlabel(pmap.axis_labels[0])
    ax.set_ylabel(pmap.axis_labels[1])


_GOAL_STYLE = {"marker": "*", "color": "white", "markeredgecolor": "black", "linestyle": "none"}


def _mark_goal(ax: Any, pmap: PolicyMap, size: float) -> None:
    ax.plot(*pmap.goal, markersize=size, **_GOAL_STYLE)


def _goal_handle() -> Line2D:
    return Line2D([], [], markersize=12, label="goal (episode ends)", **_GOAL_STYLE)


def draw_policy_map(pmap: PolicyMap, title: str | None = None) -> Figure:
    """Draw a :class:`PolicyMap`: the value map (log scale, colour bar) beside the greedy-action map.

    Each node's arrow points from the node to the node its greedy action leads to
    (the env's rule table), in the action's colour; the legend names the actions. A
    cross marks a node whose greedy action would lose the landmark (the env does not
    execute it), a star the goal. Without values only the action map is drawn.
    Every grid cell is at least :data:`MIN_CELL_PIXELS` pixels wide.

    :param pmap: the map, from :func:`policy_map`.
    :param title: the figure's title (e.g. the model, env and step count).
    :return: the figure, on an Agg canvas.
    """
    nx, ny = pmap.grid
    has_values = pmap.values is not None
    width, height, boxes = _panel_layout(pmap.grid, 2 if has_values else 1)
    figure = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    FigureCanvasAgg(figure)
    cell_points = boxes[0][2] / nx * 72 / DPI  # a cell's side in points
    if title:
        figure.suptitle(title, fontsize=11, y=1 - 12 / height, va="top")

    if has_values:
        ax = figure.add_axes([b / s for b, s in zip(boxes[0], (width, height, width, height))])
        norm = value_scale(pmap.values)
        cmap = colormaps["viridis"].with_extremes(under=BELOW_FLOOR_COLOUR, bad="white")
        grey = below_scale(pmap.values, norm)
        shown = np.where(grey, norm.vmin / 2, pmap.values)
        image = ax.imshow(shown, norm=norm, cmap=cmap, extent=(-0.5, nx - 0.5, ny - 0.5, -0.5), interpolation="none")
        _setup_map_axes(ax, pmap)
        _mark_goal(ax, pmap, 0.8 * cell_points)
        ax.set_title(f"{pmap.value_label}, log scale", fontsize=10)
        below = int(grey.sum())
        left, bottom, panel_width, panel_height = boxes[0]
        bar_box = (left + panel_width + 12, bottom, 14, panel_height)
        bar = figure.colorbar(
            image, cax=figure.add_axes([b / s for b, s in zip(bar_box, (width, height, width, height))]),
            extend="min" if below else "neither",
        )  # fmt: skip
        if norm.vmax / norm.vmin < 100:  # under two decades: name a few values, not only the powers of ten
            bar.set_ticks(
                np.geomspace(norm.vmin, norm.vmax, 5),
                labels=[f"{v:.2g}" for v in np.geomspace(norm.vmin, norm.vmax, 5)],
            )
            bar.ax.minorticks_off()
        bar.set_label(
            f"{pmap.value_label}\ngrey: {floor_text(pmap.values, norm)} ({counted(below, 'node')})"
            if below
            else pmap.value_label,
            fontsize=9,
        )

    ax = figure.add_axes([b / s for b, s in zip(boxes[-1], (width, height, width, height))])
    _setup_map_axes(ax, pmap)
    lines = dict(color="#DDDDDD", linewidth=0.6, zorder=0)  # cell borders (as two collections: cheap to draw)
    ax.vlines(np.arange(0.5, nx - 1), -0.5, ny - 0.5, **lines)
    ax.hlines(np.arange(0.5, ny - 1), -0.5, nx - 0.5, **lines)
    ax.set_title("greedy action (arrow: to the node it leads to)", fontsize=10)
    handles = []
    for action, name in enumerate(pmap.action_names):
        ys, xs = np.nonzero((pmap.actions == action) & ~pmap.lost)
        colour = ACTION_COLOURS[action % len(ACTION_COLOURS)]
        ax.quiver(
            xs, ys, pmap.moves[ys, xs, 0], pmap.moves[ys, xs, 1],
            angles="xy", scale_units="xy", scale=1 / 0.75, pivot="middle", color=colour, label=name,
            width=0.12 / max(nx, ny), headwidth=3.5, headlength=3.5, headaxislength=3.2,
        )  # fmt: skip
        handles.append(Line2D([], [], color=colour, marker=r"$\rightarrow$", markersize=14, linestyle="none"))
        handles[-1].set_label(f"{name} ({counted(int(np.sum(pmap.actions == action)), 'node')})")
    ys, xs = np.nonzero(pmap.lost)
    lost_style = {"marker": "x", "color": LOST_COLOUR, "markeredgewidth": 2, "linestyle": "none"}
    ax.plot(xs, ys, markersize=0.6 * cell_points, **lost_style)
    handles.append(Line2D([], [], markersize=8, label=f"loses the landmark ({counted(len(xs), 'node')})", **lost_style))
    _mark_goal(ax, pmap, 0.8 * cell_points)
    handles.append(_goal_handle())
    ax.legend(
        handles=handles,
        title="greedy action\n(arrow: from a node to the\nnode the action leads to)",
        loc="upper left",
        bbox_to_anchor=(1.03, 1.0),
        fontsize=9,
        title_fontsize=9,
        frameon=False,
    )
    return figure


def figure_to_image(figure: Figure) -> np.ndarray:
    """The figure rendered as an ``(H, W, 3)`` uint8 RGB array (e.g. for a TensorBoard ``Image``)."""
    canvas = figure.canvas if isinstance(figure.canvas, FigureCanvasAgg) else FigureCanvasAgg(figure)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def policy_map_image(model: Any, env: Any, title: str | None = None) -> np.ndarray:
    """:func:`policy_map` drawn by :func:`draw_policy_map`, as an ``(H, W, 3)`` uint8 RGB array."""
    return figure_to_image(draw_policy_map(policy_map(model, env), title))


#: Per model: (when its last map was drawn, how long drawing it took), for :func:`throttled_policy_map_image`.
_DRAWN: weakref.WeakKeyDictionary[Any, tuple[float, float]] = weakref.WeakKeyDictionary()


def throttled_policy_map_image(model: Any, env: Any, title: str | None = None, share: float = 0.1) -> np.ndarray | None:
    """:func:`policy_map_image`, but at most ``share`` of the wall-clock time goes into drawing.

    The first call for a model always draws; a later call draws only when at least
    ``cost / share`` seconds have passed since the last drawing ended (``cost``: how long
    that one took), and returns None otherwise. FosterAC logs the map at every log dump,
    which on a 5x5 grid comes every few hundred steps: drawing each time would make
    training with TensorBoard many times slower.

    :param model: the model (the key of its clock; held weakly).
    :param env: its grid env, as for :func:`policy_map`.
    :param title: the figure's title.
    :param share: the largest fraction of wall-clock time spent drawing, in ``(0, 1]``.
    """
    if not 0 < share <= 1:
        raise ValueError(f"share must be in (0, 1], got {share}")
    start = time.perf_counter()
    last = _DRAWN.get(model)
    if last is not None and start - last[0] < last[1] / share:
        return None
    image = policy_map_image(model, env, title)
    end = time.perf_counter()
    _DRAWN[model] = (end, end - start)
    return image


#: The margin around what is drawn, in inches, of every saved figure.
SAVE_PAD_INCHES = 0.1


def save_figure(figure: Figure, path: str | Path) -> Path:
    """Write the figure as a PNG at ``DPI``, cropped to what is drawn and a :data:`SAVE_PAD_INCHES` margin
    (``bbox_inches="tight"``: no title, label or legend outside the canvas is clipped), creating the folder.

    :return: the path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=SAVE_PAD_INCHES)
    return path


def quiver_arrows(figure: Figure) -> dict[str, np.ndarray]:
    """The arrows of a drawn policy map, per action name: ``(k, 4)`` rows ``(x, y, dx, dy)``.

    For tests and for readers who want the drawn data back rather than pixels.
    """
    arrows: dict[str, np.ndarray] = {}
    for ax in figure.axes:
        for artist in ax.collections:
            if isinstance(artist, Quiver):
                offsets = np.asarray(artist.get_offsets(), dtype=float).reshape(-1, 2)
                arrows[artist.get_label()] = np.column_stack([offsets, np.ravel(artist.U), np.ravel(artist.V)])
    return arrows


# ---------------------------------------------------------------------------------------------- learning curves
#: One run's curve: ``(env steps, exhaustive errors, success rates)``, one entry per evaluation.
Curve = tuple[Sequence[float], Sequence[float], Sequence[float]]


@dataclass(frozen=True)
class Band:
    """An aggregate line with its 95% CI: ``value``, ``low`` and ``high`` at each of ``x`` (all ``(points,)``).

    :param x: the points (env steps, or a performance profile's thresholds), increasing.
    :param value: the aggregate (an IQM over runs, a fraction of runs).
    :param low: the CI's lower end at each point.
    :param high: its upper end.
    """

    x: np.ndarray
    value: np.ndarray
    low: np.ndarray
    high: np.ndarray


def checked_curve(learner: str, index: int, curve: Curve) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One run's curve as float arrays, checked.

    :param learner: the learner's name, for the message.
    :param index: the run's index, for the message.
    :param curve: ``(steps, errors, success rates)``.
    :raises ValueError: naming the learner and run, when the parts differ in length or are empty, steps are not
        increasing, an error is negative or not finite, or a success rate lies outside ``[0, 1]``.
    """
    try:
        steps, errors, successes = (np.asarray(part, dtype=np.float64).reshape(-1) for part in curve)
    except (TypeError, ValueError):
        raise ValueError(f"{learner} run {index}: a curve is (steps, errors, success rates), got {curve!r}") from None
    if not len(steps) == len(errors) == len(successes) or len(steps) == 0:
        raise ValueError(
            f"{learner} run {index}: steps, errors and success rates need one entry per evaluation, "
            f"got {len(steps)}, {len(errors)} and {len(successes)}"
        )
    if not np.all(np.isfinite(steps)) or np.any(np.diff(steps) <= 0):
        raise ValueError(f"{learner} run {index}: steps must be finite and increasing, got {steps.tolist()}")
    if np.any(~np.isfinite(errors)) or np.any(errors < 0):
        raise ValueError(f"{learner} run {index}: errors must be finite and >= 0, got {errors.tolist()}")
    if np.any(~(successes >= 0) | ~(successes <= 1)):
        raise ValueError(f"{learner} run {index}: success rates must lie in [0, 1], got {successes.tolist()}")
    return steps, errors, successes


def aligned_runs(runs: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """The runs of one learner on common steps: ``(steps (T,), scores (n_runs, 2, T))`` (error, success rate).

    The common steps are the first run's evaluation steps up to the earliest last step of
    any run (no run is extended past its own end), from the first step at which every
    run has been evaluated; each run contributes its latest evaluation at or before each
    step (its exact values when all runs share their evaluation steps).
    """
    end = min(steps[-1] for steps, _, _ in runs)
    start = max(steps[0] for steps, _, _ in runs)
    grid = runs[0][0][(runs[0][0] >= start) & (runs[0][0] <= end)]
    if len(grid) == 0:
        grid = np.array([end])
    scores = np.empty((len(runs), 2, len(grid)))
    for i, (steps, errors, successes) in enumerate(runs):
        at = np.searchsorted(steps, grid, side="right") - 1
        scores[i, 0], scores[i, 1] = errors[at], successes[at]
    return grid, scores


def plot_learning_curves(
    curves: Mapping[str, Sequence[Curve]],
    bands: Mapping[str, tuple[Band, Band]],
    path: str | Path | None,
    title: str,
    budget: int | None = None,
    solved_error: float | None = 0.05,
    linthresh: float = 0.01,
    log_steps: bool = False,
    first_step: float | None = None,
    references: Sequence[str] | None = None,
) -> Figure:
    """Learning curves of every learner: exhaustive error (symlog) beside or above success rate (linear).

    Each learner gets its aggregate over runs as a line with its band (the IQM with a 95%
    stratified-bootstrap CI from :func:`sb3_mac.experiments.curves.learning_curve_bands`), and each run a thin
    line of its own, which ends at that run's last evaluation. Error 0 lies in the symlog scale's linear part and
    above the axis, so a learner that is perfect from the start shows as a line at 0. Up to :data:`MAX_CURVES`
    learners share one pair of axes (error above success rate, one legend at the right); more are drawn one row per
    learner family (:func:`learner_panels`: error and success rate side by side, every row on the same axes, each
    baseline family beside FosterAC's reference, a legend right of each row).

    :param curves: learner name -> its runs, each ``(steps, errors, success rates)``.
    :param bands: learner name -> its ``(error band, success-rate band)``, for every learner of ``curves``.
    :param path: where to write the PNG (None: only return the figure).
    :param title: the figure's title.
    :param budget: the env-step budget every run was given, drawn as a vertical line.
    :param solved_error: the error at or below which a grid counts as solved, drawn as a
        dashed line (None: no line).
    :param linthresh: the symlog scale is linear in ``[0, linthresh]`` (stated on the axis).
    :param log_steps: a log env-step axis.
    :param first_step: the env-step axis starts here (default 0, or the first evaluation on a log axis).
    :param references: the learners drawn in every baseline family's row (:func:`learner_panels`).
    :return: the figure, on an Agg canvas.
    :raises ValueError: on an empty mapping, a learner without runs or without bands, or a malformed curve.
    """
    if not curves:
        raise ValueError("plot_learning_curves needs at least one learner, got none")
    if set(bands) != set(curves):
        raise ValueError(f"plot_learning_curves needs a band per learner of {sorted(curves)}, got {sorted(bands)}")
    if not linthresh > 0:
        raise ValueError(f"linthresh must be > 0, got {linthresh}")
    checked = {}
    for learner, runs in curves.items():
        if len(runs) == 0:
            raise ValueError(f"learner {learner!r} has no runs")
        checked[learner] = [checked_curve(learner, i, run) for i, run in enumerate(runs)]
    styles = learner_styles(list(curves))
    panels = learner_panels(list(curves), references)
    rows = len(panels)
    if rows == 1:
        figure = Figure(figsize=(10.0, 6.5), dpi=DPI, layout="constrained")
        FigureCanvasAgg(figure)
        pairs = [tuple(figure.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)}))]
    else:
        figure = Figure(figsize=(12.0, 2.6 * rows + 0.8), dpi=DPI, layout="constrained")
        FigureCanvasAgg(figure)
        grid = figure.subplots(rows, 2, sharex=True, squeeze=False)
        for ax in grid[1:, 0]:
            ax.sharey(grid[0, 0])
        for ax in grid[1:, 1]:
            ax.sharey(grid[0, 1])
        pairs = [tuple(row) for row in grid]
    highest = max(float(errors.max()) for runs in checked.values() for _, errors, _ in runs)
    first = min(float(steps[0]) for runs in checked.values() for steps, _, _ in runs)
    for (panel_title, learners), (error_ax, success_ax) in zip(panels, pairs):
        own = {learner for learner in learners if rows == 1 or learner_family(learner) == learner_family(learners[-1])}
        for learner in learners:
            style = styles[learner]
            if learner in own:
                for steps, errors, successes in checked[learner]:
                    for ax, values in ((error_ax, errors), (success_ax, successes)):
                        ax.plot(steps, values, color=style.colour, linewidth=0.6, alpha=0.3, gid="run")
            for ax, column, band in zip((error_ax, success_ax), (0, 1), bands[learner]):
                label = f"{learner} (IQM of {counted(len(curves[learner]), 'run')}, 95% CI)" if column == 0 else None
                ax.plot(
                    band.x,
                    band.value,
                    label=label,
                    marker=style.marker,
                    markersize=4,
                    markevery=max(1, len(band.x) // 12),
                    **style.line(),
                )  # fmt: skip (a marker per learner: curves that coincide, e.g. at error 0, stay visible)
                ax.fill_between(
                    band.x, band.low, band.high, color=style.colour, alpha=0.18 if style.highlighted else 0.1,
                    linewidth=0,
                )  # fmt: skip
        if solved_error is not None:
            error_ax.axhline(
                solved_error, color="grey", linestyle="--", linewidth=0.8, label=f"solved: <= {solved_error}"
            )
        if budget is not None:
            for ax in (error_ax, success_ax):
                ax.axvline(budget, color="black", linestyle=":", linewidth=1)
            error_ax.plot([], [], color="black", linestyle=":", linewidth=1, label=f"budget: {budget:,} steps")
        error_ax.set_yscale("symlog", linthresh=linthresh, linscale=0.5)
        error_ax.axhline(0, color="black", linewidth=0.5)
        success_ax.set_ylim(-0.04, 1.04)
        for ax in (error_ax, success_ax):
            ax.grid(True, color="#EEEEEE", linewidth=0.6)
        if panel_title:
            error_ax.set_title(panel_title, fontsize=10, loc="left")
        handles, labels = error_ax.get_legend_handles_labels()
        handles.append(Line2D([], [], color="grey", linewidth=0.6))
        labels.append("thin lines: single runs")
        if rows == 1:
            handles, labels = unique_legend(handles, labels)
            figure.legend(handles, labels, loc="outside right upper", **LEGEND_STYLE)
        else:
            legend_right(success_ax, handles, labels)
    error_axes, success_axes = [pair[0] for pair in pairs], [pair[1] for pair in pairs]
    error_axes[0].set_ylim(-0.25 * linthresh, 3 * max(highest, linthresh * 10))  # 0 above the axis, in the linear part
    error_label = f"exhaustive error\n(wrong moves per start;\nsymlog, linear below {linthresh:g})"
    for ax in error_axes:
        ax.set_ylabel(error_label, fontsize=9 if rows > 1 else None)
    for ax in success_axes:
        ax.set_ylabel("success rate\n(starts reaching the goal)", fontsize=9 if rows > 1 else None)
    for ax in (success_axes[-1], error_axes[-1]) if rows > 1 else (success_axes[-1],):
        ax.set_xlabel("env steps")
    if log_steps:
        error_axes[0].set_xscale("log")
    left = first_step if first_step is not None else (first if log_steps else 0)
    error_axes[0].set_xlim(left, None if budget is None else (budget * 1.05 if log_steps else None))
    figure.suptitle(wrapped_title(title, figure.get_figwidth(), 11), fontsize=11)
    if path is not None:
        save_figure(figure, path)
    return figure


def plot_performance_profiles(
    profiles: Mapping[str, Band],
    solved: Mapping[str, tuple[int, int]],
    path: str | Path | None,
    title: str,
    xlabel: str = r"env steps $\tau$",
    log_x: bool = False,
    references: Sequence[str] | None = None,
) -> Figure:
    """Performance profiles (Agarwal et al., 2021): per learner, the fraction of runs with a value ``<= tau``.

    With steps-to-solve as the value, that is the fraction of runs solved within ``tau`` env steps;
    an unsolved run is never within and stays counted. The bands are the profiles' 95% CIs (rliable's, from
    :func:`sb3_mac.experiments.curves.profile_bands`). Up to :data:`MAX_CURVES` learners share one panel; more are
    drawn one panel per learner family on shared axes (:func:`learner_panels`), each with its legend at its right.

    :param profiles: learner name -> its profile, a band over the thresholds ``tau`` (its ``x``, increasing;
        the same for every learner).
    :param solved: learner name -> ``(runs solved, runs)``, for the legend.
    :param path: where to write the PNG (None: only return the figure).
    :param title: the figure's title.
    :param xlabel: what ``tau`` measures.
    :param log_x: a log ``tau`` axis.
    :param references: the learners drawn in every baseline family's panel (:func:`learner_panels`).
    :return: the figure, on an Agg canvas.
    :raises ValueError: on no learner, a learner without runs, or thresholds that are not increasing.
    """
    if not profiles or set(solved) != set(profiles) or any(n == 0 for _, n in solved.values()):
        raise ValueError(f"plot_performance_profiles needs at least one run per learner, got {dict(solved)}")
    taus = np.asarray(next(iter(profiles.values())).x, dtype=float)
    if taus.ndim != 1 or len(taus) < 2 or np.any(np.diff(taus) <= 0):
        raise ValueError(f"taus must be increasing, got {taus.tolist()}")
    styles = learner_styles(list(profiles))
    panels = learner_panels(list(profiles), references)
    figure = Figure(figsize=(9.0, 4.5 if len(panels) == 1 else 2.4 * len(panels) + 0.8), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    every = max(1, len(taus) // 12)
    for ax, (panel_title, learners) in zip(axes, panels):
        for learner in learners:
            style, band = styles[learner], profiles[learner]
            label = f"{learner} ({solved[learner][0]}/{solved[learner][1]} solved)"
            ax.plot(taus, band.value, marker=style.marker, markersize=4, markevery=every, label=label, **style.line())
            alpha = 0.18 if style.highlighted else 0.1
            ax.fill_between(taus, band.low, band.high, color=style.colour, alpha=alpha, linewidth=0)
        ax.set_ylabel(r"runs within $\tau$" + "\n(fraction, 95% CI)")
        ax.grid(True, color="#EEEEEE", linewidth=0.6)
        if panel_title:
            ax.set_title(panel_title, fontsize=10, loc="left")
        legend_right(ax)
    axes[0].set_ylim(-0.02, 1.02)
    if log_x:
        axes[0].set_xscale("log")
    axes[0].set_xlim(taus[0], taus[-1])
    axes[-1].set_xlabel(xlabel)
    figure.suptitle(wrapped_title(title, figure.get_figwidth(), 11), fontsize=11)
    if path is not None:
        save_figure(figure, path)
    return figure


#: One point of a scaling curve: ``(number of nodes, (value, low, high), in the fit)``; the middle is an estimate
#: with its CI (an :class:`~sb3_mac.experiments.statistics.Estimate` is one).
ScalingPoint = tuple[float, tuple[float, float, float], bool]


def plot_scaling(
    panels: Mapping[str, Mapping[str, Sequence[ScalingPoint]]],
    path: str | Path | None,
    title: str,
    references: Sequence[str] | None = None,
) -> Figure:
    """Scaling curves on log-log axes, one row per measure (steps-to-solve, time-to-solve, ...).

    Each learner is a line through its IQMs with their 95% CIs as error bars; a filled marker is a
    size in the exponent's fit, a hollow one a size left out of it. Up to :data:`MAX_CURVES` learners share a
    measure's panel; more are drawn one column per learner family (:func:`learner_panels`), every panel of a
    measure on the same axes. One legend, right of the panels.

    :param panels: y-axis label -> learner -> its points ``(nodes, (value, low, high), in the fit)``.
    :param path: where to write the PNG (None: only return the figure).
    :param title: the figure's title.
    :param references: the learners drawn in every baseline family's panel (:func:`learner_panels`).
    :return: the figure, on an Agg canvas.
    """
    if not panels or any(not curves for curves in panels.values()):
        raise ValueError(f"plot_scaling needs at least one learner per panel, got {dict(panels)}")
    learners = list(dict.fromkeys(learner for curves in panels.values() for learner in curves))
    styles = learner_styles(learners)
    columns = learner_panels(learners, references)
    single = len(columns) == 1
    width = 5.0 * len(panels) if single else 4.0 * len(columns)
    height = 4.5 if single else 3.4 * len(panels)
    figure = Figure(figsize=(width + 3.0, height + 0.6), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    if single:  # the measures side by side
        grid = figure.subplots(1, len(panels), squeeze=False)
        cells = [((ylabel, curves), columns[0], grid[0, i]) for i, (ylabel, curves) in enumerate(panels.items())]
    else:  # one row per measure, one column per family; a row shares its y-axis
        grid = figure.subplots(len(panels), len(columns), sharex=True, sharey="row", squeeze=False)
        cells = [
            ((ylabel, curves), column, grid[i, j])
            for i, (ylabel, curves) in enumerate(panels.items())
            for j, column in enumerate(columns)
        ]
    for (ylabel, curves), (column_title, shown), ax in cells:
        for learner in shown:
            if learner not in curves:
                continue
            style, points = styles[learner], curves[learner]
            nodes = np.array([p[0] for p in points], float)
            estimates = np.array([tuple(p[1]) for p in points], float).reshape(-1, 3)  # (value, low, high) each
            values = estimates[:, 0]
            errors = np.array([values - estimates[:, 1], estimates[:, 2] - values])
            ax.errorbar(
                nodes,
                values,
                yerr=errors,
                capsize=3,
                label=learner,
                **{**style.line(), "linewidth": style.linewidth * 0.7},
            )
            fitted = np.array([p[2] for p in points], bool)
            ax.scatter(nodes[fitted], values[fitted], color=style.colour, marker=style.marker, zorder=style.zorder + 1)
            ax.scatter(
                nodes[~fitted], values[~fitted], facecolors="white", edgecolors=style.colour, marker=style.marker,
                zorder=style.zorder + 1,
            )  # fmt: skip
        ax.set_xscale("log")
        ax.set_yscale("log")
        if single or ax in grid[-1]:
            ax.set_xlabel("nodes (grid size)")
        if single or ax is grid[list(panels).index(ylabel), 0]:
            ax.set_ylabel(ylabel)
        ax.grid(True, which="both", color="#EEEEEE", linewidth=0.6)
        if column_title:
            ax.set_title(wrapped_title(column_title, width / len(columns), 9), fontsize=9, loc="left")
    handles, labels = [], []
    for ax in grid.ravel():
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    handles, labels = unique_legend(handles, labels)
    figure.legend(handles, labels, loc="outside right upper", **LEGEND_STYLE)
    figure.suptitle(wrapped_title(f"{title} (IQM, 95% CI; hollow: not in the fit)", width + 3.0, 11), fontsize=11)
    if path is not None:
        save_figure(figure, path)
    return figure


# ------------------------------------------------------------------------------------------- robot runs
#: The colours of robot runs and of bar series: seven (one per start bearing of the paper's tests), no two alike,
#: none near the landmark's red: Okabe-Ito's blue, orange, bluish green and black, Tol's light red, wine and indigo.
#: Runs cycle them with :data:`LINE_STYLES`, so no two runs share both.
RUN_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#EE99AA", "#882255", "#332288", "#000000")


def run_label(label: str, status: str) -> str:
    """A run's legend entry: ``"<label>: <status>"``, or ``label`` alone when it already ends with its status
    (``"45 deg: step_limit"``), so that the status is not said twice."""
    status = str(status).strip()
    if not status or re.search(rf"(?<!\w){re.escape(status)}$", label.rstrip()):
        return label
    return f"{label}: {status}"


def plot_trajectories(
    runs: Sequence[tuple[str, Any]], path: str | Path, title: str, landmark_xy: tuple[float, float] | None = None
) -> Path:
    """A top-down plot of robot paths (MAC runs): start dot, path, final heading arrow, landmark square.

    Each run has its own colour and line style; the legend (one entry per run, with its status:
    :func:`run_label`) is right of the axes, and the title wraps to the figure's width.

    :param runs: ``(label, record)`` pairs; each record's ``trajectory.poses`` are ``(x, y, heading_deg)`` and its
        ``status`` is said after the label, unless the label already ends with it.
    :param path: the PNG to write.
    :param title: the figure title.
    :param landmark_xy: where to mark the landmark (world metres), if known.
    :return: the path written.
    """
    figure = Figure(figsize=(7.5, 5), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    for index, (label, record) in enumerate(runs):
        poses = np.array([p for p in record.trajectory.poses if p is not None], dtype=float)
        if len(poses) == 0:
            continue
        colour = RUN_COLOURS[index % len(RUN_COLOURS)]
        style = LINE_STYLES[(index // len(RUN_COLOURS)) % len(LINE_STYLES)]
        ax.plot(poses[:, 0], poses[:, 1], lw=1.4, color=colour, linestyle=style, label=run_label(label, record.status))
        ax.plot(poses[0, 0], poses[0, 1], "o", color=colour, ms=4)
        x, y, heading = poses[-1]
        dx, dy = 0.05 * math.cos(math.radians(heading)), 0.05 * math.sin(math.radians(heading))
        ax.arrow(x, y, dx, dy, head_width=0.03, color=colour)
    if landmark_xy is not None:
        ax.plot(*landmark_xy, "s", color="red", ms=9, label="landmark")
    ax.plot([], [], "o", color="grey", ms=4, label="start (dot); arrow: final heading")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(wrapped_title(title, 5.0, 10), fontsize=10)
    ax.grid(alpha=0.3)
    legend_right(ax, fontsize=7)
    return save_figure(figure, path)


def frame_grid(
    columns: Sequence[tuple[str, Sequence[tuple[str, np.ndarray]]]],
    path: str | Path,
    title: str,
    marks: Sequence[Sequence[tuple[float, float] | None]] | None = None,
) -> Path:
    """Camera frames in a grid, one column per ``(column title, [(caption, frame), ...])``, every frame captioned.

    :param columns: per column its title (e.g. the robot) and its frames with their captions, top to bottom.
    :param path: the PNG to write.
    :param title: the figure title (wrapped to the figure's width).
    :param marks: per column, per frame, a detected landmark centre to mark (x), or None; the image centre is
        marked (+) on every frame that has a mark entry.
    :return: the path written.
    """
    if not columns or any(not frames for _, frames in columns):
        raise ValueError("frame_grid needs at least one column, each with at least one frame")
    rows = max(len(frames) for _, frames in columns)
    figure = Figure(figsize=(2.9 * len(columns), 2.5 * rows + 0.5), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, len(columns), squeeze=False)
    for j, (column_title, frames) in enumerate(columns):
        for i in range(rows):
            ax = axes[i, j]
            ax.axis("off")
            if i >= len(frames):
                continue
            caption, frame = frames[i]
            ax.imshow(frame)
            h, w = frame.shape[:2]
            mark = None if marks is None else marks[j][i]
            if marks is not None:
                ax.plot((w - 1) / 2, (h - 1) / 2, "+", color="white", ms=10, mew=1.5)
            if mark is not None and not (math.isnan(mark[0]) or math.isnan(mark[1])):
                ax.plot(*mark, "x", color="yellow", ms=10, mew=2)
            text = f"{column_title}: {caption}" if column_title else caption
            ax.set_title(wrapped_title(text, 2.7, 8), fontsize=8)
    figure.suptitle(wrapped_title(title, figure.get_figwidth(), 10), fontsize=10)
    return save_figure(figure, path)


def frame_strip(
    frames: Sequence[np.ndarray],
    centres: Sequence[tuple[float, float]],
    labels: Sequence[str],
    path: str | Path,
    title: str,
) -> Path:
    """Camera frames side by side, each captioned, with the detected landmark centre (x) and the image centre (+).

    :param frames: RGB frames.
    :param centres: the detected centre per frame (NaN: not visible).
    :param labels: a caption per frame.
    :param path: the PNG to write.
    :param title: the figure title (wrapped to the figure's width).
    :return: the path written.
    """
    if not len(frames) == len(centres) == len(labels):
        raise ValueError(f"frame_strip needs a centre and a caption per frame, got {len(frames)}, {len(centres)}, "
                         f"{len(labels)}")  # fmt: skip
    columns = [("", [(label, frame)]) for frame, label in zip(frames, labels)]
    return frame_grid(columns, path, title, marks=[[tuple(c)] for c in centres])


# ------------------------------------------------------------------------------------------- paper figures
@dataclass(frozen=True)
class BarSeries:
    """One series of a grouped bar chart: a value per category, optionally with a CI ``(low, high)`` each.

    :param label: the legend entry.
    :param values: one value per category (NaN: no bar).
    :param low: the CI's lower ends (or None: no error bars).
    :param high: the CI's upper ends.
    :param hatch: a matplotlib hatch (e.g. ``"//"`` for the paper's numbers), or ``""``.
    """

    label: str
    values: Sequence[float]
    low: Sequence[float] | None = None
    high: Sequence[float] | None = None
    hatch: str = ""


#: A grid size as the paper names it, ``"9x7"`` (columns x rows of nodes).
GRID_SIZE = re.compile(r"\d+x\d+")


def category_label(categories: Sequence[str]) -> str:
    """The default x label of a bar chart: ``"grid size (nodes, columns x rows)"`` when every category is a grid
    size (``"9x7"``), else ``""`` (no label: a caller that knows what the categories are says so)."""
    if categories and all(GRID_SIZE.fullmatch(str(category).strip()) for category in categories):
        return "grid size (nodes, columns x rows)"
    return ""


def plot_grouped_bars(
    panels: Sequence[tuple[str, Sequence[str], Sequence[BarSeries]]],
    ylabel: str,
    path: str | Path,
    title: str | None = None,
    floors: Sequence[Sequence[float] | None] | None = None,
    floor_label: str = "floor",
    sharey: bool = True,
    xlabel: str | None = None,
) -> Path:
    """Grouped bar charts side by side, in the manner of the paper's Figs. 12-17 (one panel per table).

    The panels share their y-axis (``sharey``), so that ours beside the paper's compares by height; a bar of
    exactly 0 is labelled "0" (otherwise it would not show); a floor (e.g. a robot's goal-entry distance) is a
    black line across its category's bars, not a bar; each panel's legend is right of it. The ``i``-th series of
    every panel takes the ``i``-th of :data:`RUN_COLOURS`, so that a series beside its counterpart of another panel
    (ours beside the paper's) has its colour.

    :param panels: ``(panel title, category labels, series)`` per panel; every series has a value per category.
    :param ylabel: the y-axis label (shared).
    :param path: the PNG to write.
    :param title: the figure title.
    :param floors: per panel, a floor per category (NaN: none), or None for a panel without; None: no floors.
    :param floor_label: the floors' legend entry.
    :param sharey: one y-axis for every panel.
    :param xlabel: what the categories are (e.g. ``"navigation unit (grid size)"``); by default
        :func:`category_label`'s.
    :return: the path written.
    :raises ValueError: naming the series or panel, when a series or a floor list does not have one value per
        category, or ``floors`` does not have one entry per panel.
    """
    if floors is not None and len(floors) != len(panels):
        raise ValueError(f"floors needs one entry per panel ({len(panels)}), got {len(floors)}")
    if xlabel is None:
        xlabel = category_label([category for _, categories, _ in panels for category in categories])
    width_inches = max(5.5, 5.6 * len(panels))
    figure = Figure(figsize=(width_inches, 4.0), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(1, len(panels), squeeze=False, sharey=sharey)[0]
    zeros = []
    for index, (ax, (panel_title, categories, series)) in enumerate(zip(axes, panels)):
        x = np.arange(len(categories))
        width = 0.8 / max(1, len(series))
        for i, s in enumerate(series):
            values = np.asarray(s.values, dtype=float)
            if len(values) != len(categories):
                raise ValueError(f"series {s.label!r} has {len(values)} values for {len(categories)} categories")
            errors = None
            if s.low is not None and s.high is not None:
                errors = np.vstack([values - np.asarray(s.low, float), np.asarray(s.high, float) - values])
                errors = np.where(np.isfinite(errors), np.maximum(errors, 0.0), 0.0)
            where = x + (i - (len(series) - 1) / 2) * width
            ax.bar(
                where, np.nan_to_num(values), width, yerr=errors, capsize=2, label=s.label, hatch=s.hatch,
                color=RUN_COLOURS[i % len(RUN_COLOURS)], edgecolor="black", linewidth=0.4,
            )  # fmt: skip
            for position, value in zip(where, values):
                if value == 0:
                    zeros.append((ax, position))
        floor = None if floors is None else floors[index]
        if floor is not None:
            if len(floor) != len(categories):
                raise ValueError(f"panel {panel_title!r}: {len(floor)} floors for {len(categories)} categories")
            for position, value in zip(x, np.asarray(floor, dtype=float)):
                if math.isfinite(value):
                    ax.hlines(value, position - 0.45, position + 0.45, colors="black", linewidth=1.6, zorder=4)
            ax.plot([], [], color="black", linewidth=1.6, label=floor_label)
        ax.set_xticks(x, categories, fontsize=8)
        ax.set_title(wrapped_title(panel_title, 4.0, 9), fontsize=9)
        ax.set_ylabel(ylabel)
        if xlabel:
            ax.set_xlabel(xlabel)
        ax.yaxis.set_tick_params(labelleft=True)
        ax.grid(axis="y", alpha=0.3)
        legend_right(ax, fontsize=7)
    for ax, position in zeros:  # after every panel: the shared scale is known
        ax.annotate(
            "0", (position, 0), xytext=(0, 2), textcoords="offset points", ha="center", va="bottom", fontsize=7,
            color="black",
        )  # fmt: skip
    if title:
        figure.suptitle(wrapped_title(title, width_inches, 10), fontsize=10)
    return save_figure(figure, path)
