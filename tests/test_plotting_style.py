"""Every kind of figure of sb3_mac.plotting reads at a glance: built from small fixtures and saved, each one's texts
lie inside the saved picture, no legend covers an axes' data area, legend labels are unique, every learner has its
own colour and line style (FosterAC's the thickest), given by its name, more than six learners go one panel per
family, panels that set ours beside the paper's share their y-axis, a zero bar says "0" and a floor is a line; every
palette's colours lie apart, and FosterAC's far from the baselines'."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_hex, to_rgb
from matplotlib.image import imread
from matplotlib.patches import Rectangle
from matplotlib.text import Text

import mac_envs  # noqa: F401  (registers the envs)
from sb3_mac import plotting
from sb3_mac.experiments.comparison import SCALING_ROWS
from sb3_mac.experiments.learners import COMPARED_ROWS, LEARNERS
from sb3_mac.foster_ac import FosterAC

#: The comparison's fourteen rows: more than six curves, four families.
MANY = [f"{learner}:{row}" for learner in ("foster_ac_winner", "foster_ac_population", "ppo", "a2c", "dqn",
        "ppo_placecells", "dqn_placecells") for row in ("defaults", "tuned")]  # fmt: skip
FEW = ["foster_ac", "ppo", "a2c"]


@pytest.fixture
def saved(monkeypatch):
    """Every figure the plotting functions save, with its path (the functions that return a path hide it)."""
    figures = []
    save = plotting.save_figure

    def keep(figure, path):
        figures.append((figure, save(figure, path)))
        return figures[-1][1]

    monkeypatch.setattr(plotting, "save_figure", keep)
    return figures


def _overlap(a, b, slack: float = 0.5) -> bool:
    return a.x0 < b.x1 - slack and b.x0 < a.x1 - slack and a.y0 < b.y1 - slack and b.y0 < a.y1 - slack


def legends(figure):
    return [*figure.legends, *(ax.get_legend() for ax in figure.axes if ax.get_legend() is not None)]


def drawn_texts(figure):
    """The texts the figure draws: every visible non-empty text, with tick labels only of the ticks in view
    (matplotlib keeps labels of ticks beyond the limits, undrawn)."""
    ticks, shown = set(), []
    for ax in figure.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if not (ax.axison and axis.get_visible()):
                for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                    ticks.update((id(tick.label1), id(tick.label2)))
                continue
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                ticks.update((id(tick.label1), id(tick.label2)))
            shown += [label for tick in axis._update_ticks() for label in (tick.label1, tick.label2)]
    texts = [t for t in figure.findobj(Text) if id(t) not in ticks] + shown
    return [t for t in texts if t.get_visible() and t.get_text().strip()]


def check_readable(figure, path) -> None:
    """The saved PNG is the figure's tight box; every text lies inside it and inside the canvas; no legend covers
    any axes; every legend's labels are unique."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    tight = figure.get_tightbbox(renderer).padded(plotting.SAVE_PAD_INCHES)
    height, width = imread(path).shape[:2]
    assert abs(width - tight.width * plotting.DPI) <= 4 and abs(height - tight.height * plotting.DPI) <= 4, path
    box = tight.transformed(figure.dpi_scale_trans)
    canvas = figure.bbox
    texts = drawn_texts(figure)
    assert texts
    for text in texts:
        extent = text.get_window_extent(renderer)
        for frame in (box, canvas):
            inside = (extent.x0 >= frame.x0 - 1 and extent.x1 <= frame.x1 + 1 and extent.y0 >= frame.y0 - 1
                      and extent.y1 <= frame.y1 + 1)  # fmt: skip
            assert inside, (path.name, repr(text.get_text()), extent, frame)
    for legend in legends(figure):
        labels = [t.get_text() for t in legend.get_texts()]
        assert len(labels) == len(set(labels)), labels
        for ax in figure.axes:
            assert not _overlap(legend.get_window_extent(renderer), ax.get_window_extent(renderer)), (path.name, labels)


def learner_lines(ax, learners):
    """The aggregate line of each learner drawn in ``ax`` (its label begins with the learner's name)."""
    lines = {}
    for line in ax.lines:
        label = line.get_label()
        for learner in learners:
            if label == learner or label.startswith(f"{learner} ("):
                lines[learner] = line
    return lines


def check_styles(ax, learners) -> None:
    lines = learner_lines(ax, learners)
    assert lines, ax.get_title()
    styles = [(line.get_color(), str(line.get_linestyle())) for line in lines.values()]
    assert len(styles) == len(set(styles)), styles  # one colour and line style per learner
    strong = [line.get_linewidth() for name, line in lines.items() if plotting.is_highlighted(name)]
    muted = [line.get_linewidth() for name, line in lines.items() if not plotting.is_highlighted(name)]
    if strong and muted:
        assert min(strong) > max(muted)  # FosterAC highlighted, the baselines muted


# ------------------------------------------------------------------------------------------ fixtures
def curves(learners):
    steps = np.arange(1000, 6001, 1000)
    runs = {
        name: [(steps, np.geomspace(60, 0.01 + i, 6) * (1 + 0.1 * seed), np.linspace(0, 1, 6)) for seed in range(2)]
        for i, name in enumerate(learners)
    }
    bands = {}
    for name, group in runs.items():
        errors, successes = (np.array([run[k] for run in group]) for k in (1, 2))
        bands[name] = tuple(
            plotting.Band(steps, v.mean(axis=0), v.min(axis=0), v.max(axis=0)) for v in (errors, successes)
        )
    return runs, bands


def profiles(learners):
    taus = np.geomspace(1000, 300_000, 20)
    return (
        {n: plotting.Band(taus, np.linspace(0, 1 - 0.05 * i, 20), np.zeros(20), np.ones(20)) for i, n in
         enumerate(learners)},
        {n: (3, 4) for n in learners},
    )  # fmt: skip


def scaling(labels):
    points = {
        label: [
            (25.0, (1e3 * (i + 1), 900.0, 1.2e3 * (i + 1)), True),
            (400.0, (8e3 * (i + 1), 7e3, 9e3 * (i + 1)), False),
        ]
        for i, label in enumerate(labels)
    }
    return {"steps-to-solve (env steps)": points, "time-to-solve (CPU s)": points}


def record(status, angle):
    a = np.radians(angle)
    poses = [(0.1 * t * np.cos(a), 0.1 * t * np.sin(a), angle) for t in range(8)]
    return SimpleNamespace(status=status, trajectory=SimpleNamespace(poses=[None, *poses]))


# ------------------------------------------------------------------------------------------ the figures
@pytest.mark.parametrize("learners", [FEW, MANY], ids=["3 learners", "14 learners"])
def test_learning_curves_read(tmp_path, learners):
    runs, bands = curves(learners)
    path = tmp_path / "curves.png"
    figure = plotting.plot_learning_curves(runs, bands, path, "CameraGrid-v0 20x20, a title " * 4, budget=6000,
                                           log_steps=True)  # fmt: skip
    check_readable(figure, path)
    panels = plotting.learner_panels(learners)
    assert len(figure.axes) == 2 * len(panels)
    for (_, shown), ax in zip(panels, figure.axes[::2]):
        assert len(shown) <= plotting.MAX_CURVES
        check_styles(ax, shown)
    if len(learners) > plotting.MAX_CURVES:
        assert [title.split(",")[0] for title, _ in panels] == ["FosterAC", "PPO", "A2C", "DQN"]
        assert all("foster_ac_winner:defaults" in shown for _, shown in panels)  # the reference, in every panel
        assert len({ax.get_ylim() for ax in figure.axes[::2]}) == 1  # the rows share their axes
        assert len({ax.get_xlim() for ax in figure.axes}) == 1
    else:
        assert len(figure.legends) == 1  # one legend, right of the axes


@pytest.mark.parametrize("learners", [FEW, MANY], ids=["3 learners", "14 learners"])
def test_performance_profiles_read(tmp_path, learners):
    bands, solved = profiles(learners)
    path = tmp_path / "profile.png"
    figure = plotting.plot_performance_profiles(bands, solved, path, "Performance profiles, CameraGrid-v0 20x20",
                                                log_x=True)  # fmt: skip
    check_readable(figure, path)
    assert len(figure.axes) == len(plotting.learner_panels(learners))
    for (_, shown), ax in zip(plotting.learner_panels(learners), figure.axes):
        check_styles(ax, shown)
    assert len({ax.get_ylim() for ax in figure.axes}) == 1


@pytest.mark.parametrize(
    "labels",
    [["foster_ac_winner:defaults CameraGrid-v0", "ppo:tuned CameraGrid-v0"],
     [f"{row} {env}" for env in ("CameraGrid-v0", "NavigationGrid-v0") for row in
      ("dqn:tuned", "foster_ac_population:shipped", "foster_ac_winner:defaults", "ppo:tuned")]],
    ids=["2 curves", "8 curves"],
)  # fmt: skip
def test_scaling_reads(tmp_path, labels):
    path = tmp_path / "scaling.png"
    figure = plotting.plot_scaling(scaling(labels), path, "Scaling with the grid")
    check_readable(figure, path)
    for ax in figure.axes:
        assert len(ax.get_legend_handles_labels()[1]) <= plotting.MAX_CURVES
    if len(labels) > plotting.MAX_CURVES:  # a row per measure, a column per family; the reference in each
        assert len(figure.axes) == 2 * 3
        dqn = next(ax for ax in figure.axes if ax.get_title(loc="left").startswith("DQN"))
        shown = dqn.get_legend_handles_labels()[1]
        assert "foster_ac_population:shipped CameraGrid-v0" in shown and "dqn:tuned NavigationGrid-v0" in shown


def test_trajectories_read(tmp_path, saved):
    runs = [(f"peoplebot {b:+d} deg", record(s, b)) for b, s in ((-45, "reached"), (0, "contact"), (45, "lost"))]
    title = "peoplebot (simulated), the paper's protocol: camera 20x20, navigation 11x11 (robot frame at start)"
    plotting.plot_trajectories(runs * 4, tmp_path / "t.png", title, landmark_xy=(1.5, 0.0))
    ((figure, path),) = saved
    check_readable(figure, path)
    lines = [line for line in figure.axes[0].lines if line.get_label().startswith("peoplebot")]
    assert len({(line.get_color(), line.get_linestyle()) for line in lines}) == 12  # twelve runs, twelve styles
    first = [line.get_color() for line in lines[: len(plotting.RUN_COLOURS)]]
    assert len(set(first)) == len(plotting.RUN_COLOURS)  # the first seven runs: seven colours, all solid


def test_a_run_says_its_status_once(tmp_path, saved):
    """A label without the status gets it appended; one that already ends with it (the robot tests' labels) keeps
    it once, not "step_limit: step_limit"."""
    runs = [("peoplebot +45 deg", record("reached", 45)), ("45 deg: step_limit", record("step_limit", 45)),
            ("0 deg step_limit", record("step_limit", 0)), ("-45 deg: unreached", record("reached", -45))]  # fmt: skip
    plotting.plot_trajectories(runs, tmp_path / "t.png", "statuses")
    ((figure, path),) = saved
    check_readable(figure, path)
    labels = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    said = ["peoplebot +45 deg: reached", "45 deg: step_limit", "0 deg step_limit", "-45 deg: unreached: reached"]
    assert labels[:4] == said  # "unreached" does not end with the word "reached"


def test_frame_strips_and_grids_label_every_frame(tmp_path, saved):
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (120, 160, 3), dtype=np.uint8) for _ in range(6)]
    plotting.frame_strip(frames, [(80.0, 60.0)] * 5 + [(np.nan, np.nan)], [f"frame {i}" for i in range(6)],
                         tmp_path / "strip.png", "aibo (simulated), landmark at 45 deg, the paper's protocol: "
                         "reached, final 12.3 cm (x: detected centre, +: image centre)")  # fmt: skip
    captions = ("first frame (172x143 px), landmark 20 deg left at 1.5 m", "close-up: landmark straight ahead")
    columns = [(robot, list(zip(captions, frames[:2]))) for robot in ("aibo", "minibot")]
    plotting.frame_grid(columns, tmp_path / "grid.png", "Each robot's camera as the simulator renders it")
    for figure, path in saved:
        check_readable(figure, path)
        shown = [ax for ax in figure.axes if ax.images]
        assert shown and all(ax.get_title() for ax in shown)  # every frame captioned
    assert saved[1][0].axes[0].get_title().startswith("aibo: first")


def test_bars_label_zeros_draw_floors_as_lines_and_share_the_y_axis(tmp_path, saved):
    cats = ["5x5", "9x7", "11x11"]
    paper = ("paper (Table 14)", cats, [plotting.BarSeries(f"camera {c}", [15.0, 10.0, 8.0], hatch="//") for c in cats])
    ours = ("ours, simulated aibo", cats, [plotting.BarSeries(f"camera {c}", [2.4, 0.0, 1.0]) for c in cats])
    plotting.plot_grouped_bars([paper, ours], "final distance (cm)", tmp_path / "bars.png",
                               "full MAC test on the aibo", floors=[None, [3.9, 3.9, 3.9]],
                               floor_label="goal-entry distance")  # fmt: skip
    ((figure, path),) = saved
    check_readable(figure, path)
    left, right = figure.axes
    assert left.get_ylim() == right.get_ylim()  # ours beside the paper's, on one scale
    zeros = [t for t in right.texts if t.get_text() == "0"]
    assert len(zeros) == 3  # the three zero bars of ours, one per camera size
    bars = [p for p in right.patches if isinstance(p, Rectangle) and p.get_height() > 0]
    assert len(bars) == 6  # 9 bars, 3 of them 0: the floor is no bar
    floors = [c for c in right.collections if isinstance(c, LineCollection)]
    assert len(floors) >= 1 and "goal-entry distance" in [t.get_text() for t in right.get_legend().get_texts()]
    for ax in (left, right):  # the i-th series of each panel in the i-th shared colour: ours beside the paper's
        colours = [to_hex(p.get_facecolor()) for p in ax.patches if isinstance(p, Rectangle)]
        assert colours == [c.lower() for c in plotting.RUN_COLOURS[:3] for _ in cats]
        assert ax.get_xlabel() == "grid size (nodes, columns x rows)"  # the categories are grid sizes


def test_bars_take_the_x_label_given(tmp_path, saved):
    series = [plotting.BarSeries("Dist", [1.0, 2.0]), plotting.BarSeries("S. error", [0.5, 0.7])]
    plotting.plot_grouped_bars([("ours", ["5x5", "9x7"], series)], "pixels", tmp_path / "a.png",
                               xlabel="camera unit (grid size)")  # fmt: skip
    plotting.plot_grouped_bars([("ours", ["aibo", "minibot"], series)], "pixels", tmp_path / "b.png")
    (given, _), (other, path) = saved
    assert given.axes[0].get_xlabel() == "camera unit (grid size)"
    assert other.axes[0].get_xlabel() == ""  # not grid sizes: no label guessed
    check_readable(other, path)


def test_the_policy_map_reads(tmp_path):
    model = FosterAC("PlaceCellPolicy", gym.make("CameraGrid-v0", grid=(5, 5)), seed=0)
    figure = plotting.draw_policy_map(plotting.policy_map(model, model.get_env()), "FosterAC on CameraGrid-v0 5x5")
    path = plotting.save_figure(figure, tmp_path / "map.png")
    check_readable(figure, path)


def test_styles_and_panels():
    styles = plotting.learner_styles(MANY)
    assert len({(s.colour, s.linestyle) for s in styles.values()}) == len(MANY)
    assert all(s.highlighted == name.startswith("foster_ac") for name, s in styles.items())
    assert plotting.learner_family("ppo_placecells:tuned") == "PPO"
    assert plotting.learner_family("foster_ac_population:shipped NavigationGrid-v0") == "FosterAC"
    assert plotting.learner_panels(FEW) == [("", FEW)]
    with pytest.raises(ValueError, match=r"references \['sac'\]"):
        plotting.learner_panels(MANY, references=["sac"])


# ------------------------------------------------------------------------------------------ colours
#: No two colours of one palette closer than this, in CIELAB (CIE 1976 delta E, D65): the pairs a picture review
#: found alike (Okabe-Ito's orange and vermillion, 33; its blue and sky blue, 26) are closer.
MIN_DELTA_E = 35.0
#: ... nor, seen with simulated deuteranopia or protanopia (Machado et al. 2009, severity 1), closer than this.
MIN_DELTA_E_CVD = 15.0
#: FosterAC's colours no closer than this to any baseline's (Tol's light blue #88CCEE beside #0072B2 was 39).
MIN_HIGHLIGHT_DELTA_E = 40.0
#: Machado et al.'s (2009) simulation matrices at severity 1, on linear RGB.
CVD = {
    "deuteranopia": np.array([[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413],
                              [-0.011820, 0.042940, 0.968881]]),
    "protanopia": np.array([[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216],
                            [-0.003882, -0.048116, 1.051998]]),
}  # fmt: skip
#: Every palette of the style, by name.
PALETTES = {
    "ACTION_COLOURS": plotting.ACTION_COLOURS,
    "HIGHLIGHT_COLOURS": plotting.HIGHLIGHT_COLOURS,
    "MUTED_COLOURS": plotting.MUTED_COLOURS,
    "HIGHLIGHT_COLOURS + MUTED_COLOURS (the learners of one figure)": plotting.HIGHLIGHT_COLOURS
    + plotting.MUTED_COLOURS,
    "RUN_COLOURS": plotting.RUN_COLOURS,
}


def lab(colour, vision: str = "normal") -> np.ndarray:
    """A matplotlib colour in CIELAB (D65), as seen with normal vision or one of :data:`CVD`'s."""
    srgb = np.array(to_rgb(colour))
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    if vision != "normal":
        linear = np.clip(CVD[vision] @ linear, 0, 1)
    to_xyz = np.array([[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750],
                       [0.0193339, 0.1191920, 0.9503041]])  # fmt: skip
    xyz = to_xyz @ linear / to_xyz.sum(axis=1)  # relative to the white point
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def delta_e(a, b, vision: str = "normal") -> float:
    return float(np.linalg.norm(lab(a, vision) - lab(b, vision)))


def too_close(pairs, least: float, least_cvd: float) -> list[tuple[str, str, str, float]]:
    """The pairs closer than ``least`` (normal vision) or ``least_cvd`` (either simulated deficiency)."""
    close = []
    for a, b in pairs:
        for vision, bound in (("normal", least), *((kind, least_cvd) for kind in CVD)):
            if delta_e(a, b, vision) < bound:
                close.append((a, b, vision, round(delta_e(a, b, vision), 1)))
    return close


def test_the_colour_measure():
    assert np.allclose(lab("white"), [100, 0, 0], atol=0.01) and np.allclose(lab("black"), 0, atol=0.01)
    assert np.allclose(lab("#FF0000"), [53.24, 80.09, 67.20], atol=0.05)  # sRGB red's published CIELAB
    assert delta_e("#D55E00", "#E69F00") < MIN_DELTA_E and delta_e("#0072B2", "#56B4E9") < MIN_DELTA_E
    assert delta_e("#0072B2", "#88CCEE") < MIN_HIGHLIGHT_DELTA_E  # the pairs the review found alike, caught
    assert delta_e("#FF0000", "#00AA00", "deuteranopia") < MIN_DELTA_E_CVD < delta_e("#FF0000", "#00AA00") / 4
    assert delta_e("#0072B2", "#AA4499", "protanopia") < MIN_DELTA_E_CVD  # blue and purple, alike without red cones


@pytest.mark.parametrize("name", PALETTES)
def test_no_two_colours_of_a_palette_look_alike(name):
    palette = PALETTES[name]
    assert len({to_hex(c) for c in palette}) == len(palette), palette
    assert too_close(itertools.combinations(palette, 2), MIN_DELTA_E, MIN_DELTA_E_CVD) == [], name


def test_foster_acs_colours_are_far_from_every_baselines():
    pairs = list(itertools.product(plotting.HIGHLIGHT_COLOURS, plotting.MUTED_COLOURS))
    assert too_close(pairs, MIN_HIGHLIGHT_DELTA_E, MIN_DELTA_E_CVD) == []
    figure = [*COMPARISON, *MANY, *FEW, "foster_ac_sparse:tuned", "sac:defaults"]  # and names of no table
    styles = plotting.learner_styles(figure)
    strong = {s.colour for s in styles.values() if s.highlighted}
    muted = {s.colour for s in styles.values() if not s.highlighted}
    assert strong and muted and too_close(itertools.product(strong, muted), MIN_HIGHLIGHT_DELTA_E, 0) == []


def test_run_colours_stay_clear_of_the_landmark():
    assert all(delta_e(colour, "red") >= MIN_DELTA_E for colour in plotting.RUN_COLOURS)


# ------------------------------------------------------------------------------------------ a learner's style
#: The comparison's learners: every learner of the table in both compared rows (one figure of 24 curves).
COMPARISON = [f"{learner}:{row}" for learner in LEARNERS for row in COMPARED_ROWS]
#: The scaling plot's curves: its rows at both envs.
SCALING = [f"{row} {env}" for row in SCALING_ROWS for env in ("CameraGrid-v0", "NavigationGrid-v0")]


def _key(style) -> tuple[str, str]:
    return style.colour, str(style.linestyle)


@pytest.mark.parametrize("figure", [COMPARISON, SCALING, MANY, FEW], ids=["comparison", "scaling", "MANY", "FEW"])
def test_within_a_figure_no_two_learners_share_colour_and_line_style(figure):
    styles = plotting.learner_styles(figure)
    assert len({_key(s) for s in styles.values()}) == len(figure)
    assert styles == {learner: plotting.learner_style(learner) for learner in figure}  # none needed moving
    for learner, style in styles.items():
        assert style.highlighted == learner.startswith("foster_ac")
        assert style.colour in (plotting.HIGHLIGHT_COLOURS if style.highlighted else plotting.MUTED_COLOURS)
    assert min(s.linewidth for s in styles.values() if s.highlighted) > max(
        s.linewidth for s in styles.values() if not s.highlighted
    )
    for family in {plotting.learner_family(learner) for learner in figure}:  # a family's panel: its own colours
        members = {learner.split(":")[0] for learner in figure if plotting.learner_family(learner) == family}
        assert len({plotting.learner_style(m).colour for m in members}) == len(members), family


def test_a_learner_is_drawn_alike_in_every_figure():
    """The style of a learner is a function of its name: in two figures with different learners, in different
    orders, each learner shared by them is drawn with the same colour, line style and marker."""
    one = plotting.learner_styles(["foster_ac_winner:defaults", "ppo:tuned", "dqn:tuned", "a2c:defaults"])
    two = plotting.learner_styles(["dqn:tuned", "q_learning:tuned", "ppo:tuned", "foster_ac_population:shipped",
                                   "foster_ac_winner:defaults"])  # fmt: skip
    for learner in set(one) & set(two):
        assert one[learner] == two[learner], learner
    every = plotting.learner_styles(COMPARISON)
    rng = np.random.default_rng(0)
    for size in (2, 5, 9, 16):
        subset = list(rng.choice(COMPARISON, size, replace=False))
        assert all(plotting.learner_styles(subset)[learner] == every[learner] for learner in subset)
    # a learner's rows and envs: one colour and marker, another line style each
    rows = [plotting.learner_style(f"dqn:{row} {env}") for row in ("defaults", "tuned") for env in
            ("CameraGrid-v0", "NavigationGrid-v0")]  # fmt: skip
    assert len({(s.colour, s.marker) for s in rows}) == 1 and len({str(s.linestyle) for s in rows}) == 4


def test_learners_that_would_look_alike_are_told_apart():
    """Two names of one style (a name outside the table, a learner and its bare name) get distinct styles
    whatever their order; the learner first in alphabetical order keeps its own."""
    clash = ["foster_ac_winner", "foster_ac", "ppo", "ppo:defaults"]
    assert _key(plotting.learner_style("foster_ac")) == _key(plotting.learner_style("foster_ac_winner"))
    for order in (clash, clash[::-1]):
        styles = plotting.learner_styles(order)
        assert len({_key(s) for s in styles.values()}) == len(clash)
        assert styles["foster_ac"] == plotting.learner_style("foster_ac") and styles["ppo"] == plotting.learner_style(
            "ppo"
        )
    names = [f"learner_{i}" for i in range(30)]  # 30 names outside the table: 5 colours x 6 line styles
    assert len({_key(s) for s in plotting.learner_styles(names).values()}) == 30


def test_a_single_run_is_one_run(tmp_path):
    runs, bands = curves(["foster_ac", "ppo"])
    runs["foster_ac"] = runs["foster_ac"][:1]
    figure = plotting.plot_learning_curves(runs, bands, None, "one run")
    labels = [t.get_text() for t in figure.legends[0].get_texts()]
    assert labels[:2] == ["foster_ac (IQM of 1 run, 95% CI)", "ppo (IQM of 2 runs, 95% CI)"]
    assert plotting.counted(0, "node") == "0 nodes" and plotting.counted(1, "node") == "1 node"
