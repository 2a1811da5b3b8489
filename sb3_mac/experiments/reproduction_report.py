"""The reproduction's document (docs/RESULTS.md): the protocol, training, Tables 3-4 under both test-start
protocols and the selection, the robot tests on the simulated robots under the paper's protocol (Tables 5-14), the
tilt cut's calibration and the goal-entry distance's sensitivity, the robot tests' summary, the paper's own
defects, the headline and the discussion, from what :mod:`sb3_mac.experiments.reproduction` measured; and the
README's results table.

Every outcome of a trial is read through :mod:`sb3_mac.experiments.trial_outcomes` (the camera test's Dist over
all trials, the signed excess, reaching, contact, the two-sided "within 2 cm"). A measurement a robot could not
make (no ground truth) is None in a trial row and printed ``n/a``.
"""

from __future__ import annotations

import inspect
import math
import re
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mac.experiments import paper
from sb3_mac.experiments import reproduction as rep
from sb3_mac.experiments.formatting import finite, fmt, mean, size_name
from sb3_mac.experiments.robot_trials import camera_budget
from sb3_mac.experiments.runner import atomic_write
from sb3_mac.experiments.statistics import iqm_curve_ci, solved_fraction_ci
from sb3_mac.experiments.trial_outcomes import NOT_IN_VIEW_DIST, WITHIN_CM, camera_dist, counts, excess
from sb3_mac.mac.options import PAPER

#: The markers of the README's results block.
README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


def iqm_estimate(values: Sequence[float], seed: int = 0) -> tuple[float, float, float]:
    """IQM of per-run values with its 95% stratified-bootstrap CI (rliable, through the statistics module's
    vectorised IQM: a one-point curve); a single value is its own CI.

    :param values: the per-run values (at least one).
    :param seed: the bootstrap's seed.
    :return: ``(iqm, low, high)``.
    """
    point, ci = iqm_curve_ci({"x": np.asarray(values, dtype=float)[:, None]}, seed=seed)["x"]
    return float(point[0]), float(ci[0, 0]), float(ci[1, 0])


def ci_text(values: Iterable[float | None], digits: int = 1, seed: int = 0) -> str:
    """IQM [95% CI] of per-trial values (None and NaN left out), or '-' when there are none.

    :param values: the per-trial values.
    :param digits: decimals.
    :param seed: the bootstrap's seed.
    """
    values = finite(values)
    if not values:
        return "-"
    value, low, high = iqm_estimate(values, seed)
    return f"{value:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def update_readme(headline: str, readme: str | Path = Path("README.md")) -> None:
    """Replace the README's results block (between :data:`README_START` and :data:`README_END`) by ``headline``'s
    results table (its ``|`` lines, :func:`results_table`) and :data:`README_TABLE_NOTE`; a README without the markers
    is left as it is. The headline's bullets stay in RESULTS.md.

    :param headline: the headline (:func:`report`'s, or :func:`committed_results_table`'s lines joined).
    :param readme: the README (default: ``README.md`` in the current directory, the repository's root).
    :raises ValueError: the headline has no results table.
    """
    readme = Path(readme)
    text = readme.read_text()
    if README_START in text and README_END in text:
        table = [line for line in headline.splitlines() if line.startswith("|")]
        if not table:
            raise ValueError("the headline has no results table (its '|' lines) for the README")
        block = "\n".join([README_START, *table, "", README_TABLE_NOTE, README_END])
        text = re.sub(re.escape(README_START) + ".*?" + re.escape(README_END), lambda _: block, text, flags=re.S)
        atomic_write(readme, text)


#: The line under the README's results table.
README_TABLE_NOTE = (
    "Each cell is the range over the paper's six sizes of that unit (Tables 13-14: per navigation unit, over the "
    "camera units); *ours worse at*: the sizes where ours is above the paper's number (Tables 3-4: the exhaustive "
    "error or the 97.5th percentile of the paper's-protocol draws). Written by `python scripts/reproduce_paper.py "
    "--update-readme`, or from the committed docs/RESULTS.md and docs/data/reproduction_trials.jsonl by `python "
    "scripts/reproduce_paper.py --readme-only`. Every table, figure and the discussion: "
    "[docs/RESULTS.md](docs/RESULTS.md); our own controller, PPO/DQN units, the hand-coded baseline and the held-out "
    "starts: [docs/robot_tests.md](docs/robot_tests.md)."
)
#: The measure of each row of the results table, by the paper's table.
TABLE_MEASURES = {
    "grid": "wrong moves per test start",
    "camera": "Dist: landmark to image centre (px)",
    "mac": "mean final distance to the landmark (cm)",
}
#: The grid rows' decimals: RESULTS.md's (the committed rows are read back from there).
GRID_DIGITS = 4


def results_table(
    grid_errors: Mapping[str, Mapping[tuple[int, int], tuple[float, float]]],
    rows: Sequence[Mapping[str, Any]],
    options: str = PAPER.name,
) -> list[str]:
    """The results table of the README and of RESULTS.md's headline: one row per table of the paper compared with
    ours (Tables 3 and 4 on the grids; per simulated robot with a paper table, the camera test's Dist, Tables 8 and
    11, and the full MAC test's final distance, Tables 13 and 14): the paper's range over its sizes, ours, and at how
    many sizes ours is worse. The same lines from the run's measurements (:func:`report`) and from the committed
    documents (:func:`committed_results_table`): the grid errors are rounded to RESULTS.md's decimals first.

    :param grid_errors: per env id and grid, the selected network's ``(exhaustive error, 97.5th percentile of the
        paper's-protocol draws)``.
    :param rows: the robot trials' rows (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`); those of the
        controller ``options`` are used.
    :param options: the controller's options name (the paper's protocol: ``"paper"``).
    """
    from mac_envs.robots import load_profile

    def rounded(value: float) -> float:
        return float(f"{value:.{GRID_DIGITS}f}")

    protocol = "the paper's protocol" if options == PAPER.name else f"controller `{options}`, NOT the paper's protocol"
    lines = [
        f"| Muse & Wermter 2009, ours simulated ({protocol}) | measure | the paper | ours | ours worse at |",
        "|---|---|---:|---:|---:|",
    ]

    def row(name, kind, papers: Sequence[float], ours: Sequence[float], worse: int, digits: int, paper_digits=None):
        lines.append(
            f"| {name} | {TABLE_MEASURES[kind]} | {_range(papers, paper_digits or digits)} | {_range(ours, digits)} "
            f"| {worse}/{len(ours)} sizes |"
        )

    for env_id, name in (("CameraGrid-v0", "Table 3: camera unit"), ("NavigationGrid-v0", "Table 4: navigation unit")):
        errors = {g: tuple(map(rounded, v)) for g, v in sorted(grid_errors.get(env_id, {}).items())}
        papers = {g: float(paper.SIMULATED_ERROR[env_id][g]) for g in errors}
        worse = sum(max(errors[g]) > papers[g] for g in errors)
        if errors:
            row(f"{name}, on its grid", "grid", list(papers.values()), [e[0] for e in errors.values()], worse, 4)
    mine = [r for r in rows if r["options"] == options]
    robots = list(dict.fromkeys(r["robot"] for r in mine))
    by = group_rows(mine)

    def sizes(kind: str, robot: str, index: int) -> list[tuple[int, int]]:  # ascending by nodes
        return sorted({k[index] for k in by if k[:2] == (kind, robot)}, key=lambda g: (g[0] * g[1], g))

    for robot in robots:  # the camera test: Tables 8 and 11
        summary, cams = paper.CAMERA_SUMMARY.get(robot), sizes("camera", robot, 3)
        if summary and cams:
            nav0 = sizes("camera", robot, 4)[0]
            width = int(load_profile(robot).camera.image_size[0])
            dist = {g: dist_over_all_trials(by["camera", robot, options, g, nav0], width) for g in cams}
            papers = {g: float(summary["error"][g]) for g in cams}
            row(f"{summary['name']}: camera test, {robot}", "camera", list(papers.values()), list(dist.values()),
                len(worse_sizes(dist, papers)), 1)  # fmt: skip
    for robot in robots:  # the full MAC test: Tables 13 and 14, per navigation unit over the camera units
        ptable, navs, cams = paper.MAC_TABLES.get(robot), sizes("mac", robot, 4), sizes("mac", robot, 3)
        if ptable and navs:
            final = {n: mean(r["final_distance_cm"] for c in cams for r in by["mac", robot, options, c, n])
                     for n in navs}  # fmt: skip
            papers = {n: float(np.mean([float(ptable["cm"][n, c]) for c in cams])) for n in navs}
            row(f"{ptable['name']}: full MAC test, {robot}", "mac", list(papers.values()), list(final.values()),
                len(worse_sizes(final, papers)), 1, paper_digits=2)  # fmt: skip
    return lines


def committed_grid_errors(results_md: str) -> dict[str, dict[tuple[int, int], tuple[float, float]]]:
    """The selected networks' grid errors as RESULTS.md prints them (Tables 3 and 4: the columns ``ours,
    exhaustive`` and ``ours, paper's protocol``), for :func:`results_table`.

    :param results_md: the text of docs/RESULTS.md.
    :raises ValueError: a table or one of its columns is not there.
    """
    errors: dict[str, dict[tuple[int, int], tuple[float, float]]] = {}
    for env_id, table_name in (("CameraGrid-v0", "Table 3"), ("NavigationGrid-v0", "Table 4")):
        section = re.search(rf"^## {table_name} \(.*?(?=^## )", results_md, flags=re.S | re.M)
        if section is None:
            raise ValueError(f"RESULTS.md has no '## {table_name}' section")
        table = [line.strip().strip("|").split(" | ") for line in section.group(0).splitlines() if line.startswith("|")]
        if not table:
            raise ValueError(f"RESULTS.md's {table_name} section has no table")
        header = [cell.strip() for cell in table[0]]
        try:
            exhaustive, drawn = header.index("ours, exhaustive"), header.index("ours, paper's protocol")
        except ValueError as error:
            raise ValueError(f"RESULTS.md's {table_name} misses a column of ours: {error}") from None
        errors[env_id] = {}
        for cells in table[2:]:
            nx, ny = (int(v) for v in cells[0].strip().split("x"))
            upper = re.fullmatch(r"\S+ \[\S+, (\S+)\]", cells[drawn].strip())
            if upper is None:
                raise ValueError(f"RESULTS.md's {table_name}, size {cells[0].strip()}: no draws' interval")
            errors[env_id][nx, ny] = (float(cells[exhaustive].split()[0]), float(upper.group(1)))
    return errors


def committed_results_table(docs: str | Path = Path("docs")) -> list[str]:
    """:func:`results_table` from the committed documents, with nothing trained or run: the grid errors from
    ``<docs>/RESULTS.md`` (:func:`committed_grid_errors`), the robot trials from
    ``<docs>/data/reproduction_trials.jsonl``; the paper's protocol's rows.

    :param docs: the documents' folder.
    """
    import json

    docs = Path(docs)
    grid_errors = committed_grid_errors((docs / "RESULTS.md").read_text())
    text = (docs / REPRODUCTION_ROWS).read_text()
    rows = [json.loads(line) for line in text.splitlines() if line.strip()]
    return results_table(grid_errors, rows)


#: What each unit's test-time action selection is, in words.
SELECTION_WORDS = {False: "drawn by Eq. 6 (Table 1's roulette wheel over the actor's probabilities; seeded per trial)",
                   True: "greedy (the highest-probability move)"}  # fmt: skip
#: The robot tests' document and committed rows, relative to the docs folder.
ROBOT_TESTS_DOC = "robot_tests.md"
ROBOT_TESTS_ROWS = Path("data") / "robot_tests_trials.jsonl"
#: The reproduction's per-trial rows, relative to the docs folder.
REPRODUCTION_ROWS = Path("data") / "reproduction_trials.jsonl"
#: The heading of the robot tests' summary in RESULTS.md.
ROBOT_TESTS_HEADING = "## Our controller, the baselines and held-out starts (from the robot tests)"


# ------------------------------------------------------------------------------------------ figures
def bar_figure(
    panels, ylabel: str, path: Path, title: str | None = None, floors=None, floor_label: str = "", xlabel=None
) -> Path:
    """Grouped bars, one panel per ``(title, categories, series)``, in the shared style of
    :func:`sb3_mac.plotting.plot_grouped_bars`: every panel on the same y-scale, legends outside the axes, zero bars
    labelled "0", floors drawn as lines, saved with ``bbox_inches="tight"`` so nothing is clipped.

    :param panels: ``(panel title, category labels, [BarSeries])`` per panel.
    :param ylabel: the y-axis label.
    :param path: the PNG.
    :param title: the figure's title.
    :param floors: per panel a floor per category, or None (no floors).
    :param floor_label: the floors' legend entry.
    :param xlabel: the x-axis label (what the categories are); default :func:`~sb3_mac.plotting.plot_grouped_bars`'s.
    """
    from sb3_mac.plotting import plot_grouped_bars

    return plot_grouped_bars(
        panels, ylabel, path, title, floors=floors, floor_label=floor_label or "floor", xlabel=xlabel
    )


# ------------------------------------------------------------------------------------------ helpers
def _grid(value) -> tuple[int, int]:
    return tuple(int(v) for v in value)  # type: ignore[return-value]


def group_rows(rows: Sequence[Mapping[str, Any]]) -> dict[tuple, list[Mapping[str, Any]]]:
    """Rows by ``(kind, robot, options name, camera grid, navigation grid)``."""
    by = defaultdict(list)
    for r in rows:
        by[r["kind"], r["robot"], r["options"], _grid(r["camera_grid"]), _grid(r["navigation_grid"])].append(r)
    return by


def count_text(rows: Sequence[Mapping[str, Any]]) -> str:
    """``reaches a/n, on target b/n, contact c (d before the goal), step limit e``."""
    c = counts(rows)
    n = c["runs"]
    return (
        f"reaches {c['reached']}/{n}, on target {c['on_target']}/{n}, contact {c['contact']} "
        f"(bad contact {c['bad_contact']}), step limit {c['step_limit']}"
    )


def _range(values: Sequence[float], digits: int = 1) -> str:
    values = finite(values)
    return "-" if not values else f"{min(values):.{digits}f}-{max(values):.{digits}f}"


def dist_over_all_trials(trials: Sequence[Mapping[str, Any]], image_width: int) -> float:
    """The camera test's Dist, as the paper's: the mean over all trials of
    :func:`~sb3_mac.experiments.trial_outcomes.camera_dist` (a landmark not in view counts half the image width).

    :param trials: camera-test rows.
    :param image_width: the robot's image width, px.
    """
    return mean(camera_dist(r, image_width) for r in trials)


def worse_sizes(ours: Mapping[Any, float], papers: Mapping[Any, float]) -> list:
    """The keys where ours is larger (worse: farther, more pixels) than the paper's."""
    return [k for k in ours if not math.isnan(ours[k]) and ours[k] > papers[k]]


def options_text(options) -> str:
    """The controller's choices in words (the protocol section)."""
    from sb3_mac.mac.mappings import GOAL_BAND_STEPS, TILT_CUT_EXPONENTS

    band = (
        f"our goal band ({GOAL_BAND_STEPS} camera steps' image shift)"
        if options.goal_band
        else "the uniform cut (each node an equal share of the image, the paper's 'each node covers a region of the "
        "image 40x40 pixels')"
    )
    corrected = [
        *(["corrected by the landmark's pixel offset where the head lags"] if options.head_lag_correction else []),
        *(["the tilt read from the landmark's pixel everywhere"] if options.pixel_direction else []),
    ]
    direction = (
        f"the head's pan and tilt, {' and '.join(corrected)} (ours)"
        if corrected
        else "the head's pan and tilt as they are"
    )
    return (
        f"`{options.name}` (`sb3_mac.mac.options`): the camera unit's node is the landmark's pixel under {band}; "
        f"the navigation unit's node is {direction}, its rows cut from the tilt range with the "
        f"{options.tilt_cut} tilt cut (exponent {TILT_CUT_EXPONENTS[options.tilt_cut]}, see the calibration below); "
        f"{'with' if options.hysteresis else 'no'} node hysteresis; {'with' if options.veto else 'no'} "
        f"lost-landmark veto at run time; the camera unit's moves {SELECTION_WORDS[options.camera_greedy]}; the "
        f"navigation unit's moves {SELECTION_WORDS[options.navigation_greedy]}."
    )


def selection_rule_text(plan) -> str:
    """The network selection rule of the plan, in words."""
    if plan.drawn_tie_break:
        return (
            "our tie-break (`--drawn-tie-break`, not the paper's rule): the lowest final exhaustive error, then the "
            "highest success rate, then the lowest error with the network's own drawn moves (Eq. 6, seeded), then "
            "the lowest gamma, then the lowest seed"
        )
    return (
        "the paper's rule: the lowest final exhaustive error, then the highest success rate, then the lowest gamma, "
        "then the lowest seed (the paper reports its best network per size); our drawn-move tie-break is an option "
        "(`--drawn-tie-break`), not used here"
    )


# ------------------------------------------------------------------------------------------ the document
def report(
    plan,
    results,
    best,
    selections,
    protocols,
    drawn,
    rows,
    cameras,
    navigations,
    figures,
    robot_tests_rows: Sequence[Mapping[str, Any]] | None = None,
):
    """The document's tables, its headline and its discussion: ``(tables, headline, discussion)``.

    :param plan: the :class:`~sb3_mac.experiments.reproduction.Plan`.
    :param results: every network's run result.
    :param best: the selected network per env and size (the plan's rule).
    :param selections: ``{"paper": ..., "tie_break": ...}``: what each rule selects, per env and size.
    :param protocols: the selected networks' :class:`~sb3_mac.experiments.reproduction.ProtocolErrors`.
    :param drawn: drawn-move errors of the networks asked.
    :param rows: the robot trials' rows (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`).
    :param cameras: the camera units by grid.
    :param navigations: the navigation units by grid.
    :param figures: the folder the figures go into.
    :param robot_tests_rows: the robot tests' committed rows (``docs/data/robot_tests_trials.jsonl``), or None.
    """
    from sb3_mac.experiments.tilt_cut_calibration import calibrate, profiled_values, sensitivity
    from sb3_mac.plotting import BarSeries

    lines: list[str] = []
    headline: list[str] = []
    checks = paper.consistency_checks()
    calibration = calibrate()
    by = group_rows(rows)
    options = plan.options.name
    cam_sizes, nav_sizes = list(cameras), list(navigations)
    nav0 = min(navigations, key=lambda g: g[0] * g[1])

    # ---- the protocol
    headline.append(
        f"- **Protocol**: the paper's (`{options}`): the uniform camera cut, the calibrated tilt cut, the head's "
        "angles as they are, no hysteresis, no run-time veto, and both units' moves drawn by Eq. 6; "
        f"{plan.camera_seeds} camera-test trials per bearing and {len(plan.orientations) * plan.mac_seeds} full-MAC "
        f"runs per cell, on the simulated {' and '.join(plan.robots)}."
        if plan.options == PAPER
        else f"- **Protocol**: NOT the paper's: the controller `{options}` ({options_text(plan.options)})"
    )
    lines += [
        "## The protocol (the paper's, for every number beside a paper number)",
        "",
        f"- **Robots**: the paper's two, {', '.join(plan.robots)}, simulated (`mac_envs.robots`, profiles in "
        "`docs/platforms.md`). The third shipped profile (the minibot) has no table in the paper and is not run "
        f"here, to keep the run within its time budget; the robot tests ([{ROBOT_TESTS_DOC}]({ROBOT_TESTS_DOC})) "
        "drive it.",
        f"- **Controller**: {options_text(plan.options)} Eq. 6 is the only action selection the paper describes; "
        "greedy moves are one of our options, measured in the robot tests' ablation.",
        f"- **Network selection**: {selection_rule_text(plan)}.",
        f"- **Camera test** (Tables 5-11): the landmark at {', '.join(map(str, plan.camera_angles))} deg, "
        f"{plan.camera_seeds} trials each; every (bearing, trial) is an independent start (the camera's start "
        "offset and tilt steps are drawn from the bearing and the trial's seed together). Dist: the mean over all "
        "trials (the paper's 'Error' row, which its text calls 'Dist'), a trial whose landmark is not in view at "
        f"the end counting {NOT_IN_VIEW_DIST} (the same rule on every robot); S. error: the mean over the "
        "successful trials.",
        f"- **Full MAC test** (Tables 12-14): start orientations {', '.join(map(str, plan.orientations))} deg, "
        f"{plan.mac_seeds} trials each: {len(plan.orientations) * plan.mac_seeds} runs per camera x navigation "
        f"cell, every cell; tick limit {plan.max_steps}. Final distance: the robot's front to the landmark (cm), "
        "the paper's measure.",
    ]

    # ---- training
    lines += [
        "",
        "## Training",
        "",
        f"FosterAC with its class defaults (the paper's learner; only gamma varies): {len(plan.gammas)} gammas "
        f"({', '.join(map(str, plan.gammas))}) x {plan.seeds} seeds per size, "
        f"{sum(len(s) for s in plan.sizes.values()) * len(plan.gammas) * plan.seeds} networks in all, each on "
        f"{rep.UNIT_ENVS} envs stepped together (as the robot tests' units), "
        "each trained for the fixed budget of its size (never stopped early), through the experiment runner "
        "(the zoo's training, as `python -m sb3_mac.train`).",
        "",
        "| unit | size | budget (env steps) | networks |",
        "|---|---|---:|---:|",
    ]
    for env_id, sizes in plan.sizes.items():
        for grid in sizes:
            lines.append(
                f"| {env_id} | {size_name(grid)} | {plan.budgets[env_id][grid]:,} | {len(plan.gammas) * plan.seeds} |"
            )

    # ---- Tables 3-4
    tie_changes = {}
    for env_id, table_name, fig in (
        ("CameraGrid-v0", "Table 3", "Fig. 12"),
        ("NavigationGrid-v0", "Table 4", "Fig. 13"),
    ):
        sizes = plan.sizes[env_id]
        lines += [
            "",
            f"## {table_name} ({'camera' if env_id.startswith('Camera') else 'navigation'} unit, simulated grid), "
            f"{fig}",
            "",
            "Error = wrong moves per test sample (a move is wrong if it does not reduce the Manhattan distance to the "
            "goal). Columns by protocol: **paper** = the paper's number (its protocol: evidently ceil(nx*ny/2) test "
            "starts, see the fit); **exhaustive** = ours over every non-goal start, one greedy episode each (no "
            f"sampling noise); **paper's protocol** = ours over random draws of ceil(nx*ny/2) distinct starts "
            f"({plan.draws} draws): mean, central 95% of draws, and the share of draws <= the paper's number. "
            f"The selected network is the best of its size by {selection_rule_text(plan)}. The selected network's "
            "drawn-move error (the same error with its own drawn moves, Eq. 6, seeded: what the robots drive) is "
            "shown beside the greedy one, and the next columns say how many networks tie at the top and which one our "
            "drawn-move tie-break would have chosen among them. All networks: IQM of the final exhaustive error over "
            f"the {len(plan.gammas) * plan.seeds} networks of the size with its 95% stratified-bootstrap CI (rliable), "
            "and how many reached error 0 (Wilson 95%).",
            "",
            "| size | paper | paper as k/ceil(nx*ny/2) | ours, exhaustive | ours, paper's protocol | draws <= paper "
            "| selected (gamma, seed) | selected: drawn-move error | tied at the top | tie-break would select "
            "(gamma, seed; drawn-move error) | all networks: IQM error [CI] | error 0 [CI] | "
            + " | ".join(f"best at gamma {g}" for g in plan.gammas)
            + " |",
            "|---|---:|---|---:|---|---:|---|---:|---:|---|---|---|" + "---:|" * len(plan.gammas),
        ]
        tied = rep.tied_at_top(results)
        for grid in sizes:
            printed = paper.SIMULATED_ERROR[env_id][grid]
            half = paper.half_nodes(grid)
            k = paper.fitting_numerator(printed, half)
            fit = f"{k}/{half}" if k is not None else f"none (nearest {round(float(printed) * half)}/{half})"
            p = protocols[env_id, grid]
            low, high = p.interval()
            nets = [n for n in results if n.env_id == env_id and n.grid == grid]
            errors = [results[n].final_error for n in sorted(nets, key=lambda n: (n.gamma, n.seed))]
            zero = sum(e == 0 for e in errors)
            solved = solved_fraction_ci(zero, len(errors))
            sel = best[env_id, grid]
            rule, alt = selections["paper"][env_id, grid], selections["tie_break"][env_id, grid]
            tie_changes[env_id, grid] = rule != alt
            other = f"{alt.gamma}, {alt.seed}; {drawn[alt]:.4f}" + (
                " (another network)" if rule != alt else " (the same)"
            )
            per_gamma = [min(results[n].final_error for n in nets if n.gamma == g) for g in plan.gammas]
            lines.append(
                f"| {size_name(grid)} | {printed} | {fit} | {p.exhaustive:.4f} (success {p.success_rate:.2f}) | "
                f"{p.mean:.4f} [{low:.4f}, {high:.4f}] | {p.share_at_most(float(printed)):.0%} | "
                f"{sel.gamma}, {sel.seed} | {drawn[sel]:.4f} | {len(tied[env_id, grid])} | {other} | "
                f"{ci_text(errors, 4)} | {zero}/{len(errors)} [{solved.low:.2f}, {solved.high:.2f}] | "
                + " | ".join(f"{e:.4f}" for e in per_gamma)
                + " |"
            )
        at_most = sum(
            protocols[env_id, g].exhaustive <= float(paper.SIMULATED_ERROR[env_id][g])
            and protocols[env_id, g].interval()[1] <= float(paper.SIMULATED_ERROR[env_id][g])
            for g in sizes
        )
        worst_exh = max(protocols[env_id, g].exhaustive for g in sizes)
        worst_draw = max(protocols[env_id, g].interval()[1] for g in sizes)
        headline.append(
            f"- **{table_name}** ({env_id}, the simulated grid): ours <= the paper's for {at_most}/{len(sizes)} sizes "
            "under both test-start protocols (exhaustive, and 97.5% of the paper's-protocol draws); the selected "
            f"network of every size has exhaustive error <= {worst_exh:.4f} and, under the paper's protocol, <= "
            f"{worst_draw:.4f} in 97.5% of draws; the paper's range is "
            f"{min(float(v) for v in paper.SIMULATED_ERROR[env_id].values()):.4f}-"
            f"{max(float(v) for v in paper.SIMULATED_ERROR[env_id].values()):.4f}."
        )
        cats = [size_name(g) for g in sizes]
        ivals = [protocols[env_id, g].interval() for g in sizes]
        nets_err = {g: [results[n].final_error for n in results if n.env_id == env_id and n.grid == g] for g in sizes}
        iqm = {g: iqm_estimate(v) for g, v in nets_err.items()}
        series = [
            BarSeries("paper", [float(paper.SIMULATED_ERROR[env_id][g]) for g in sizes], hatch="//"),
            BarSeries("ours, exhaustive (selected)", [protocols[env_id, g].exhaustive for g in sizes]),
            BarSeries(
                "ours, paper's protocol (selected)",
                [protocols[env_id, g].mean for g in sizes],
                [i[0] for i in ivals],
                [i[1] for i in ivals],
            ),
            BarSeries(
                "ours, IQM of all networks",
                [iqm[g][0] for g in sizes],
                [iqm[g][1] for g in sizes],
                [iqm[g][2] for g in sizes],
            ),
        ]
        name = f"fig{12 if env_id.startswith('Camera') else 13}_{env_id.split('-')[0]}_simulated.png"
        bar_figure(
            [(f"{table_name}: {env_id}", cats, series)],
            "wrong moves per sample",
            figures / name,
            xlabel=f"{env_id} grid (nodes, columns x rows)",
        )
        lines += ["", f"![{fig}: {table_name}, ours beside the paper's]({name})"]
    changed = [f"{env.split('-')[0]} {size_name(g)}" for (env, g), c in tie_changes.items() if c]
    headline.append(
        f"- **Selection**: {selection_rule_text(plan)}. Our drawn-move tie-break would have chosen another network "
        f"for {len(changed)} of {len(tie_changes)} sizes" + (f" ({', '.join(changed)})" if changed else "") + "."
    )

    # ---- camera test
    from mac_envs.robots import load_profile
    from sb3_mac.mac import CameraMapping
    from sb3_mac.mac.floors import pixel_floor

    lines += [
        "",
        "## Tables 5-11: the camera test on the simulated robots, Figs. 14-15",
        "",
        f"The landmark at {', '.join(map(str, plan.camera_angles))} deg (Table 5), {plan.camera_seeds} trials "
        "each, every (bearing, trial) an independent start; the camera starts with the landmark in view where the "
        "pan range allows; a trial succeeds when the landmark's centre is in the camera unit's goal node (the "
        "uniform cut's centre cell) within the paper's 60 s (ticks = 60 s x slew rate / step angle). Dist: pixel "
        "distance from the landmark's centre to the image centre, mean over **all** trials (a trial whose landmark "
        f"is not in view at the end counts {NOT_IN_VIEW_DIST}; the paper's 'Error' row); S. error: over the "
        "successful trials, mean and IQM [95% CI]; ideal unit's error: the mean pixel error at which an ideal unit "
        "stops, given the goal node and one step's image shift. Ends: how the trials ended (aligned: in the goal "
        "node; at_limit: the head at its pan/tilt limit; lost: the landmark left the image; not_found: never in "
        "view). Our units are the selected networks of Table 3 (FosterAC, paper defaults), the same files on "
        "every robot.",
    ]
    camera_summary = {}
    for robot in plan.robots:
        profile = load_profile(robot)
        cam = profile.camera
        width = int(cam.image_size[0])
        summary = paper.CAMERA_SUMMARY.get(robot)
        lines += [
            "",
            f"### {robot}, simulated ({cam.image_size[0]}x{cam.image_size[1]} px, budget {camera_budget(profile)} "
            "ticks)" + (f" beside {summary['name']}" if summary else " (no paper table)"),
            "",
            "| camera unit | successes | within +-90 deg | ends | Dist (px) | paper Dist | S. error mean (px) "
            "| S. error IQM [CI] | paper S. error | ideal unit's error (px) |",
            "|---|---|---|---|---:|---:|---:|---|---:|---:|",
        ]
        dist_means, s_means = [], []
        for g in cam_sizes:
            trials = by["camera", robot, options, g, nav0]
            ok = [r for r in trials if r["success"]]
            inside = [r for r in trials if abs(r["angle"]) <= 90]
            floor = pixel_floor(
                CameraMapping.from_profile(profile, g), (cam.pixels_per_pan_step, cam.pixels_per_tilt_step)
            )
            dist = dist_over_all_trials(trials, width)
            s_err = mean(r["pixel_error"] for r in ok)
            ends = defaultdict(int)
            for r in trials:
                ends[r["status"]] += 1
            p_err = summary["error"].get(g, "-") if summary else "-"
            p_s = summary["s_error"].get(g, "-") if summary else "-"
            camera_summary[robot, g] = (dist, s_err, p_err, p_s)
            lines.append(
                f"| {size_name(g)} | {len(ok)}/{len(trials)} | {sum(r['success'] for r in inside)}/{len(inside)} | "
                + ", ".join(f"{k} {v}" for k, v in sorted(ends.items()))
                + f" | {fmt(dist)} | {p_err} | {fmt(s_err)} | {ci_text([r['pixel_error'] for r in ok])} | {p_s} | "
                f"{fmt(floor)} |"
            )
            dist_means.append(dist)
            s_means.append(s_err)
        detailed = {t.grid: t for t in paper.TRIAL_TABLES if t.robot == robot}
        for g in [g for g in cam_sizes if g in ((5, 5), (20, 20))]:
            t = detailed.get(g)
            lines += [
                "",
                f"Per bearing, camera unit {size_name(g)}" + (f" (beside {t.name})" if t else "") + "; * marks a "
                f"trial whose landmark is not in view at the end ({NOT_IN_VIEW_DIST}, {width / 2:g} px):",
                "",
                "| bearing (deg) | successes | Dist per trial (px) | mean | paper: Suc | paper: Dist | paper: Avg |",
                "|---|---|---|---:|---|---|---:|",
            ]
            for angle in plan.camera_angles:
                trials = sorted(
                    [r for r in by["camera", robot, options, g, nav0] if r["angle"] == angle], key=lambda r: r["seed"]
                )
                values = ", ".join(
                    fmt(camera_dist(r, width)) + ("*" if r.get("pixel_error") is None else "") for r in trials
                )
                pt = t and angle in t.dist
                lines.append(
                    f"| {angle} | {sum(r['success'] for r in trials)}/{len(trials)} | {values} | "
                    f"{fmt(mean(camera_dist(r, width) for r in trials))} | "
                    + (
                        f"{''.join('Y' if s else 'N' for s in t.success[angle])} | "
                        f"{', '.join(f'{d:g}' for d in t.dist[angle])} | {t.row_avg[angle]} |"
                        if pt
                        else "- | - | - |"
                    )
                )
        name = f"fig14-15_camera_test_{robot}.png"
        cats = [size_name(g) for g in cam_sizes]
        ours = (f"ours, simulated {robot}", cats, [BarSeries("Dist", dist_means), BarSeries("S. error", s_means)])
        panels = [ours]
        if summary:
            panels.insert(
                0,
                (
                    f"paper ({summary['name']})",
                    cats,
                    [
                        BarSeries("Dist ('Error')", [float(summary["error"][g]) for g in cam_sizes], hatch="//"),
                        BarSeries("S. error", [float(summary["s_error"][g]) for g in cam_sizes], hatch="\\\\"),
                    ],
                ),
            )
        bar_figure(panels, "pixels", figures / name, f"camera test on the {robot}", xlabel="camera unit (grid size)")
        lines += ["", f"![camera test on the simulated {robot}]({name})"]
    for robot in plan.robots:
        cells = {g: v for (rb, g), v in camera_summary.items() if rb == robot}
        if not paper.CAMERA_SUMMARY.get(robot):
            continue
        dist = {g: v[0] for g, v in cells.items()}
        s_err = {g: v[1] for g, v in cells.items()}
        worse_d = worse_sizes(dist, {g: float(v[2]) for g, v in cells.items()})
        worse_s = worse_sizes(s_err, {g: float(v[3]) for g, v in cells.items()})
        headline.append(
            f"- **Camera test, simulated {robot}** ({paper.CAMERA_SUMMARY[robot]['name']}, paper protocol): Dist "
            f"{_range(dist.values())} px (paper {_range(float(v[2]) for v in cells.values())}), S. error "
            f"{_range(s_err.values())} px (paper {_range(float(v[3]) for v in cells.values())}); ours is worse than "
            f"the paper's on Dist for {len(worse_d)}/{len(cells)} sizes"
            + (f" ({', '.join(map(size_name, worse_d))})" if worse_d else "")
            + f" and on S. error for {len(worse_s)}/{len(cells)}"
            + (f" ({', '.join(map(size_name, worse_s))})" if worse_s else "")
            + "."
        )

    # ---- MAC test
    lines += [
        "",
        "## Tables 12-14: the full MAC test on the simulated robots, Figs. 16-17",
        "",
        f"Start orientations {', '.join(map(str, plan.orientations))} deg (Table 12), {plan.mac_seeds} trials each: "
        f"{len(plan.orientations) * plan.mac_seeds} runs per cell (the paper's cells are means of 25), tick limit "
        f"{plan.max_steps}; both units' moves drawn by Eq. 6 (seeded per trial). Final distance: the robot's front "
        "to the landmark (cm), mean over the runs of a cell (the paper's measure), beside the paper's. Goal-entry "
        "distance: the robot's front-to-landmark distance at which the centred landmark first maps into the "
        "navigation unit's goal node (bounded below by contact and by the body hiding the landmark): where a run "
        "that stops at its goal ends. Excess: final minus goal-entry distance, signed (negative: closer than the "
        "goal-entry distance). Reaches: the run ended in the goal node, or by contact where the goal-entry distance "
        f"is itself contact; on target: it reaches and |excess| <= {WITHIN_CM:g} cm (two-sided); contact: ended with "
        "the base against the landmark; bad contact: contact where the goal node begins before contact.",
    ]
    mac_rows_by_robot = {}
    for robot in plan.robots:
        ptable = paper.MAC_TABLES.get(robot)
        lines += [
            "",
            f"### {robot}, simulated" + (f", beside {ptable['name']}" if ptable else " (no paper table)"),
            "",
            "Mean final distance (cm), ours" + (" / paper" if ptable else "") + " (on target / runs):",
            "",
            "| navigation \\ camera | " + " | ".join(size_name(c) for c in cam_sizes) + " |",
            "|---|" + "---|" * len(cam_sizes),
        ]
        cells = {}
        for n in nav_sizes:
            out = []
            for c in cam_sizes:
                trials = by["mac", robot, options, c, n]
                cells[n, c] = mean(r["final_distance_cm"] for r in trials)
                k = counts(trials)
                out.append(
                    f"{fmt(cells[n, c])}"
                    + (f" / {ptable['cm'][n, c]}" if ptable else "")
                    + f" ({k['on_target']}/{k['runs']})"
                )
            lines.append(f"| {size_name(n)} | " + " | ".join(out) + " |")
        lines += [
            "",
            "Per navigation unit, pooled over the camera units:",
            "",
            "| navigation | goal entry (cm) | final, ours: mean (cm) | final IQM [CI] (cm) | paper: row mean (cm) "
            "| excess mean [min, max] (cm) | runs | reaches | on target | contact | bad contact | step limit "
            "| ticks median / most |",
            "|---|---:|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        all_rows, row_means, paper_means, goal_entries = [], {}, {}, {}
        for n in nav_sizes:
            trials = [r for c in cam_sizes for r in by["mac", robot, options, c, n]]
            goal_entries[n] = mean(r["goal_entry_cm"] for r in trials)
            all_rows += trials
            ex = finite(excess(r) for r in trials)
            k = counts(trials)
            row_means[n] = mean(r["final_distance_cm"] for r in trials)
            paper_means[n] = float(np.mean([float(ptable["cm"][n, c]) for c in cam_sizes])) if ptable else math.nan
            lines.append(
                f"| {size_name(n)} | {fmt(mean(r['goal_entry_cm'] for r in trials))} | {fmt(row_means[n])} | "
                f"{ci_text([r['final_distance_cm'] for r in trials])} | "
                f"{fmt(paper_means[n], 2) if ptable else '-'} | "
                f"{fmt(mean(ex))} [{fmt(min(ex, default=math.nan))}, {fmt(max(ex, default=math.nan))}] | "
                f"{k['runs']} | {k['reached']} | {k['on_target']} | {k['contact']} | {k['bad_contact']} | "
                f"{k['step_limit']} | {np.median([r['ticks'] for r in trials]):.0f} / "
                f"{max(r['ticks'] for r in trials)} |"
            )
        mac_rows_by_robot[robot] = all_rows
        lines += ["", f"All {robot} runs: {count_text(all_rows)}."]
        name = f"fig16-17_mac_test_{robot}.png"
        panels = []
        if ptable:
            panels.append(
                (
                    f"paper ({ptable['name']})",
                    [size_name(n) for n in nav_sizes],
                    [
                        BarSeries(f"camera {size_name(c)}", [float(ptable["cm"][n, c]) for n in nav_sizes])
                        for c in cam_sizes
                    ],
                )
            )
        panels.append(
            (
                f"ours, simulated {robot}",
                [size_name(n) for n in nav_sizes],
                [BarSeries(f"camera {size_name(c)}", [cells[n, c] for n in nav_sizes]) for c in cam_sizes],
            )
        )
        floors = [None] * (len(panels) - 1) + [
            [math.nan if goal_entries[n] is None else goal_entries[n] for n in nav_sizes]
        ]
        bar_figure(
            panels,
            "final distance (cm)",
            figures / name,
            f"full MAC test on the {robot}",
            floors=floors,
            floor_label="goal-entry distance (ours)",
            xlabel="navigation unit (grid size)",
        )
        lines += ["", f"![full MAC test on the simulated {robot}]({name})"]
        if ptable:
            worse = worse_sizes(row_means, paper_means)
            k = counts(all_rows)
            headline.append(
                f"- **Full MAC test, simulated {robot}** ({ptable['name']}, paper protocol, "
                f"{len(plan.orientations) * plan.mac_seeds} runs per cell): mean final distance per navigation unit, "
                "ours / paper (cm): "
                + ", ".join(f"{size_name(n)} {fmt(row_means[n])} / {paper_means[n]:.2f}" for n in nav_sizes)
                + "; ours is farther from the landmark than the paper's at "
                + (", ".join(map(size_name, worse)) if worse else "no size")
                + f". On target (|excess| <= {WITHIN_CM:g} cm) {k['on_target']}/{k['runs']}, contact {k['contact']} "
                f"(bad contact {k['bad_contact']}), step limit {k['step_limit']}."
            )

    # ---- the tilt cut
    lines += [
        "",
        "## The tilt cut: calibration on Table 13, test on Table 14",
        "",
        "The paper does not say how its navigation grid cuts the tilt range into rows. Our navigation mapping cuts "
        "it with a power law: row edges, from the lowest tilt, at fractions (k / ny)^exponent of the range "
        "(exponent 1: equal rows, the uniform cut this project used before). The exponent is fitted by least "
        "squares (0.80 to 2.00 in steps of 0.01, `sb3_mac/experiments/tilt_cut_calibration.py`) to the PeopleBot "
        "profile's goal-entry distances against Table 13's row means (over the six camera sizes) at the six "
        f"navigation sizes: exponent **{calibration.exponent:.2f}** (root mean square residual "
        f"{calibration.rms_cm:.1f} cm). Table 13 is the calibration; Table 14 (the Aibo) is a test it never saw. "
        "Goal-entry distances (cm):",
        "",
        *calibration.markdown(),
    ]
    worst_cal = max(calibration.rows, key=lambda r: abs(r.peoplebot_paper_cut - r.table_13))
    close = [size_name(r.grid) for r in calibration.rows if r.peoplebot_paper_cut < r.table_13 - 0.05]
    far = [size_name(r.grid) for r in calibration.rows if r.peoplebot_paper_cut > r.table_13 + 0.05]
    aibo_gap = [r.table_14 - r.aibo_paper_cut for r in calibration.rows]
    aibo_side = "closer than" if min(aibo_gap) > 0 else ("farther than" if max(aibo_gap) < 0 else "on both sides of")
    aibo_fits = max(abs(g) for g in aibo_gap) <= WITHIN_CM
    lines += [
        "",
        f"The largest PeopleBot residual is at {size_name(worst_cal.grid)} ({worst_cal.peoplebot_paper_cut:.1f} cm "
        f"against {worst_cal.table_13:.2f}); the calibrated cut is closer than Table 13 at "
        f"{', '.join(close) or 'no size'} and farther at {', '.join(far) or 'no size'}"
        + (": no power law fits every row." if close and far else ".")
        + f" On the Aibo (the test) the calibrated cut's goal-entry distances are {aibo_side} Table 14's row means, "
        f"by {min(aibo_gap):.1f} to {max(aibo_gap):.1f} cm (Table 14 minus ours): "
        + (
            f"within {WITHIN_CM:g} cm at every size."
            if aibo_fits
            else "the test does not confirm the cut together with the Aibo profile's geometry."
        ),
    ]
    uniform = plan.uniform_cut_options.name
    if plan.uniform_cut_cameras:
        lines += [
            "",
            "Measured final distances under the paper cut and under the former uniform cut (a reduced set: camera "
            f"unit{'s' if len(plan.uniform_cut_cameras) > 1 else ''} "
            f"{', '.join(map(size_name, plan.uniform_cut_cameras))} x every navigation unit, "
            f"{len(plan.orientations) * plan.uniform_cut_trials} runs per cell under the uniform cut "
            f"({plan.uniform_cut_trials} per orientation, below the paper's 25 per cell to fit the time budget; the "
            f"paper cut's column is the full test's {len(plan.orientations) * plan.mac_seeds} runs of the same "
            f"cells), otherwise the paper's protocol; controller `{uniform}`):",
            "",
            "| robot | navigation | paper cut: goal entry (cm) | paper cut: final mean (cm) | paper cut: on target "
            "| uniform cut: goal entry (cm) | uniform cut: final mean (cm) | uniform cut: on target "
            "| paper's cell (cm) |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for robot in plan.robots:
            ptable = paper.MAC_TABLES.get(robot)
            for n in nav_sizes:
                cut = [r for c in plan.uniform_cut_cameras for r in by["mac", robot, options, c, n]]
                uni = [r for c in plan.uniform_cut_cameras for r in by["mac", robot, uniform, c, n]]
                paper_cell = (
                    fmt(float(np.mean([float(ptable["cm"][n, c]) for c in plan.uniform_cut_cameras])), 2)
                    if ptable
                    else "-"
                )
                lines.append(
                    f"| {robot} | {size_name(n)} | {fmt(mean(r['goal_entry_cm'] for r in cut))} | "
                    f"{fmt(mean(r['final_distance_cm'] for r in cut))} | {counts(cut)['on_target']}/{len(cut)} | "
                    f"{fmt(mean(r['goal_entry_cm'] for r in uni))} | {fmt(mean(r['final_distance_cm'] for r in uni))} "
                    f"| {counts(uni)['on_target']}/{len(uni)} | {paper_cell} |"
                )
    headline.append(
        f"- **Tilt cut**: calibrated on Table 13 alone (exponent {calibration.exponent:.2f}, rms residual "
        f"{calibration.rms_cm:.1f} cm"
        + ("; no power law fits every row" if close and far else "")
        + ") and tested on Table 14: the simulated Aibo's goal-entry distances are "
        + (
            f"within {WITHIN_CM:g} cm of the paper's Aibo row means."
            if aibo_fits
            else f"{aibo_side} the paper's Aibo row means by {min(aibo_gap):.1f} to {max(aibo_gap):.1f} cm: the test "
            "fails."
        )
    )

    # ---- sensitivity
    lines += [
        "",
        "## How the goal-entry distance moves with the estimated profile values",
        "",
        "Two values of each profile are our estimates, not the paper's: the camera's forward offset from the pose "
        "and the height of the body part it looks over ("
        + "; ".join(f"{robot}: {profiled_values(robot)}" for robot in plan.robots)
        + "). The goal-entry distance (cm, the paper cut) with each moved alone, on a copy of the platform spec (no "
        "profile file changes); in brackets the change:",
        "",
        *sensitivity(plan.robots),
        "",
        sensitivity_text(plan.robots),
    ]

    # ---- the robot tests
    lines += ["", ROBOT_TESTS_HEADING, ""]
    lines += robot_tests_lines(robot_tests_rows)

    # ---- the paper's own consistency
    defects = paper.independent_defects(checks)
    failing = [c for c in checks if c.kind == "defect" and not c.consistent]
    guesses = [c for c in checks if c.kind == "protocol guess"]
    lines += [
        "",
        "## The paper's numbers checked against themselves",
        "",
        f"{sum(c.kind == 'defect' for c in checks)} checks of the paper's tables and captions against their own "
        "entries and against what the text says of them (`sb3_mac/experiments/paper.py`, computed from the "
        f"transcribed tables); {len(failing)} fail, from **{len(defects)} independent defects** (a defect that "
        "fails several checks counts once):",
        "",
        "| # | defect | where | what | printed / claimed | computed from the paper's own numbers |",
        "|---|---|---|---|---|---|",
    ]
    for i, (defect, failed) in enumerate(defects.items(), 1):
        for j, c in enumerate(failed):
            lines.append(
                f"| {i if j == 0 else ''} | {defect if j == 0 else '(the same)'} | {c.table} | {c.what} | {c.printed} "
                f"| {c.computed} |"
            )
    agree = defaultdict(int)
    for c in checks:
        if c.kind == "defect":
            agree[c.table] += c.consistent
    lines += [
        "",
        f"The other {sum(agree.values())} checks agree: "
        + ", ".join(
            f"{table} {n}/{sum(c.table == table and c.kind == 'defect' for c in checks)}"
            for table, n in agree.items()
            if n
        )
        + ".",
        "",
        "Apart from the defects, the check of **our guess at the paper's test protocol** for Tables 3-4 (its "
        "errors are whole numbers of wrong moves over ceil(nx*ny/2) test starts): "
        f"{sum(c.consistent for c in guesses)}/{len(guesses)} of the printed errors fit it; "
        + "; ".join(
            f"{c.table} {c.what.split(':')[0]} does not ({c.printed}: {c.computed})"
            for c in guesses
            if not c.consistent
        )
        + ". A miss there is a miss of our guess, not a defect of the paper.",
    ]
    headline.append(
        f"- **The paper's tables**: {len(defects)} independent defects ({len(failing)} of "
        f"{sum(c.kind == 'defect' for c in checks)} self-consistency checks fail), listed in the document, among "
        "them the Aibo's camera-test trials repeating the PeopleBot's and Fig. 10's caption contradicting Table 2; "
        "the check of our guess at its test protocol is listed apart."
    )
    headline.append(controller_headline(robot_tests_rows))
    grid_errors: dict[str, dict[tuple[int, int], tuple[float, float]]] = defaultdict(dict)
    for (env_id, grid), errors in protocols.items():
        grid_errors[env_id][grid] = (errors.exhaustive, errors.interval()[1])
    headline += ["", *results_table(grid_errors, rows, options)]  # the README's table (update_readme)
    return (
        "\n".join(lines) + "\n",
        "## Headline (simulated robots, the paper's protocol)\n\n" + "\n".join(headline),
        discussion(plan, protocols, rows, len(defects), mac_rows_by_robot, selections, drawn),
    )


def sensitivity_text(robots: Sequence[str]) -> str:
    """The sensitivity table's reading: the largest change each estimated value makes at its largest move."""
    from sb3_mac.experiments.tilt_cut_calibration import (
        SENSITIVITY_DELTAS_M,
        SENSITIVITY_FIELDS,
        goal_entry_cm,
        modified_platform,
    )
    from sb3_mac.mac.mappings import PAPER_TILT_CUT_EXPONENT

    parts = []
    for block, name in SENSITIVITY_FIELDS:
        moves = [
            abs(
                goal_entry_cm(robot, n, PAPER_TILT_CUT_EXPONENT, modified_platform(robot, block, name, d))
                - goal_entry_cm(robot, n, PAPER_TILT_CUT_EXPONENT)
            )
            for robot in robots
            for n in paper.NAVIGATION_SIZES
            for d in SENSITIVITY_DELTAS_M
        ]
        parts.append(f"{name} moves it by up to {max(moves):.1f} cm")
    largest = max(abs(d) for d in SENSITIVITY_DELTAS_M) * 100
    return (
        f"At moves of up to {largest:.0f} cm: " + "; ".join(parts) + ". The forward offset shifts the goal-entry "
        "distance one for one wherever the goal node begins before contact; the occluder height matters only where "
        "the camera sits behind the body's front and the body hides the landmark from the camera."
    )


def controller_headline(rows: Sequence[Mapping[str, Any]] | None) -> str:
    """RESULTS.md's headline bullet on our own controller: the link to the robot tests, and whether our controller
    meets its goal on the held-out starts (from their committed rows, where there are any).

    :param rows: the robot tests' rows, or None (not found).
    """
    from sb3_mac.experiments.robot_tests_report import held_out_goal_line

    goal = held_out_goal_line(list(rows)) if rows else None
    return (
        f"- **Our controller** (its options on), PPO/DQN units, the hand-coded baseline, fine-tuning, the ablation of "
        f"our additions and the held-out starts: [{ROBOT_TESTS_DOC}]({ROBOT_TESTS_DOC}) (summarised below)."
        + (f" {goal}" if goal else "")
    )


def refresh_robot_tests_summary(results_md: str | Path, rows: Sequence[Mapping[str, Any]]) -> str:
    """Rewrite RESULTS.md's robot-test parts from the robot tests' committed rows, with nothing trained or run: its
    headline bullet on our controller (:func:`controller_headline`) and the section under
    :data:`ROBOT_TESTS_HEADING` (:func:`robot_tests_lines`); the rest of the document is kept as it is.

    :param results_md: the document (it must exist and hold both parts).
    :param rows: the robot tests' rows.
    :return: the new text (also written, atomically).
    :raises ValueError: naming the file and the part it lacks.
    """
    path = Path(results_md)
    if not path.is_file():
        raise ValueError(f"{path}: no such file (the reproduction's document whose robot-test summary is rewritten)")
    text = path.read_text()
    lines = text.split("\n")
    bullet = [i for i, line in enumerate(lines) if line.startswith("- **Our controller**")]
    if len(bullet) != 1 or ROBOT_TESTS_HEADING not in lines:
        raise ValueError(
            f"{path}: expected one headline bullet '- **Our controller** ...' and the heading {ROBOT_TESTS_HEADING!r}"
        )
    lines[bullet[0]] = controller_headline(rows)
    start = lines.index(ROBOT_TESTS_HEADING)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    lines[start:end] = [ROBOT_TESTS_HEADING, "", *robot_tests_lines(rows), ""]
    new = "\n".join(lines)
    atomic_write(path, new)
    return new


def robot_tests_lines(rows: Sequence[Mapping[str, Any]] | None) -> list[str]:
    """The robot tests' section of RESULTS.md: the link, and the summary of their committed rows when both the rows
    and :func:`sb3_mac.experiments.robot_tests_report.results_summary` exist.

    :param rows: the robot tests' rows, or None (not found).
    """
    from sb3_mac.experiments import robot_tests_report

    lines = [
        "The paper's protocol above is what is compared with the paper. Everything about our own controller is "
        f"measured by the robot tests (`python scripts/robot_tests.py`, [{ROBOT_TESTS_DOC}]({ROBOT_TESTS_DOC})): "
        "our controller with every addition on, the ablation of each addition of ours against the paper's "
        "protocol, the held-out starts (frozen in `sb3_mac/experiments/start_sets.py`), PPO and DQN units (at "
        "least 3 seeds each), the hand-coded baseline and fine-tuning on the robot.",
        "",
    ]
    # THE CALL SITE of the robot tests' summary, guarded: the function may be missing in an older checkout.
    if not hasattr(robot_tests_report, "results_summary"):
        return [*lines, "(The robot tests' summary, `robot_tests_report.results_summary`, is not available.)"]
    if not rows:
        return [*lines, f"(The robot tests' committed rows, `docs/{ROBOT_TESTS_ROWS.as_posix()}`, are not there yet.)"]
    return [*lines, *robot_tests_report.results_summary(list(rows))]


def discussion(plan, protocols, rows, defects: int, mac_rows_by_robot, selections=None, drawn=None) -> str:
    """The document's discussion section, from the measurements.

    :param plan: the plan.
    :param protocols: the selected networks' protocol errors.
    :param rows: the robot trials' rows.
    :param defects: the number of the paper's independent defects.
    :param mac_rows_by_robot: the paper protocol's full-MAC-test rows per robot.
    :param selections: what the paper's rule and our tie-break select, per env and size (for the units' text).
    :param drawn: the drawn-move errors of the networks asked.
    """
    from sb3_mac.foster_ac import FosterAC

    defaults = {
        k: v.default
        for k, v in inspect.signature(FosterAC.__init__).parameters.items()
        if k in ("learning_rate", "critic_learning_rate", "beta", "lost_penalty", "gamma")
    }
    fits = sum(
        paper.fitting_numerator(v, paper.half_nodes(g)) is not None
        for table in paper.SIMULATED_ERROR.values()
        for g, v in table.items()
    )
    spread = {k: (p.interval()[1] - p.interval()[0]) for k, p in protocols.items()}
    widest = max(spread, key=spread.get)
    protocol = (
        f"**Test-start protocol.** {fits} of the paper's 12 simulated errors are a whole number of wrong moves over "
        "ceil(nx*ny/2) starts, so the paper evidently tested about half of the nodes; its camera 33x25 figure fits "
        "no such count. A random half is a noisy measure: over our draws, the widest central 95% range of the "
        f"selected networks is {spread[widest]:.4f} ({widest[0]} {size_name(widest[1])}). We report the exhaustive "
        "error over every start (exact) beside the paper's protocol (mean and spread over draws); with one reported "
        "draw per network, as in the paper, the best-of-15 selection also picks up that noise."
    )
    rates = (
        "**Learning rates.** The paper gives none. FosterAC's class defaults are what we train: "
        + ", ".join(f"{k} = {v}" for k, v in defaults.items())
        + " (gamma overridden per run); winner-take-all place cells (the node of the highest firing rate acts)."
    )
    lost = (
        "**Lost-landmark update.** The paper: in training, an action that would lose the landmark is not executed "
        "and its weight is decreased by 0.1. Ours: not executed, its actor weights lowered by lost_penalty = "
        f"{defaults['lost_penalty']} times the firing rate (1 at the winning node in winner mode), and the move "
        "counts as wrong in the error. On the robots, the paper's protocol executes every chosen action (the "
        "paper describes no run-time veto); our run-time veto is an option, measured in the robot tests."
    )
    goal = []
    for robot, trials in mac_rows_by_robot.items():
        per = defaultdict(list)
        for r in trials:
            per[_grid(r["navigation_grid"])].append(r["goal_entry_cm"])
        goal.append(f"{robot} " + ", ".join(f"{size_name(n)} {fmt(mean(v))}" for n, v in sorted(per.items())))
    goal_entry_para = (
        "**Goal-entry distances.** The full MAC test stops once the landmark's direction maps into the navigation "
        "unit's goal node, so the closest approach a run that stops at its goal can make is set by the robot's "
        "camera height, tilt range, body and the tilt cut, and by the grid; mean goal-entry distances (cm, the "
        f"paper cut): {'; '.join(goal)}. A final distance is comparable with the paper's only against that "
        "distance, which rests on the calibrated tilt cut and on two estimated profile values (see the sensitivity "
        "table)."
    )
    mac_text = []
    for robot, trials in mac_rows_by_robot.items():
        large = [r for r in trials if r["navigation_grid"][0] * r["navigation_grid"][1] >= 9 * 7]
        mac_text.append(f"{robot}: {count_text(large)}")
    shortfall = (
        "**The full MAC test under the paper's protocol.** With the navigation units of 9x7 and larger: "
        + "; ".join(mac_text)
        + ". "
        + units_text(selections, drawn)
        + "Under the paper's protocol both units draw their moves by Eq. 6, the navigation unit's node is the "
        "head's angles as they are (a camera slewing one step per tick lags a turning base), and nothing keeps a "
        "node from flipping at an edge: our additions address these, and the robot tests measure each of them "
        "against this protocol." + slowest_text([r for t in mac_rows_by_robot.values() for r in t], plan.max_steps)
    )
    beyond = (
        "**What we can show that the paper could not.** Exhaustive evaluation (no sampling noise), every network "
        "of the grid with seeds and bootstrap CIs (not only the best one), the robots' goal-entry distances and "
        "the sensitivity to their estimated values, and per-trial records (`docs/data/reproduction_trials.jsonl`)."
    )
    inconsistencies = (
        f"**The paper's inconsistencies.** {defects} independent defects, each with the checks it fails, in the "
        "previous section: each row states what the paper prints and what its own numbers give."
    )
    body = [protocol, rates, lost, goal_entry_para, shortfall, beyond, inconsistencies]
    return "## Discussion\n\n" + "\n\n".join(body) + "\n"


def units_text(selections, drawn) -> str:
    """A sentence on the navigation units the paper's rule selects and their drawn-move errors, beside our
    tie-break's choices (empty without them)."""
    if not selections or drawn is None:
        return ""
    keys = sorted(k for k in selections["paper"] if k[0] == "NavigationGrid-v0")
    if not keys:
        return ""

    def unit(net) -> str:
        return f"gamma {net.gamma}, drawn-move error {drawn[net]:.2f}" if net in drawn else f"gamma {net.gamma}"

    return (
        "The paper's rule selects, among the navigation networks tied at the top, the lowest gamma: "
        + "; ".join(f"{size_name(g)} {unit(selections['paper'][e, g])}" for e, g in keys)
        + " (our tie-break's choices: "
        + "; ".join(f"{size_name(g)} {unit(selections['tie_break'][e, g])}" for e, g in keys)
        + "). A unit's drawn moves (what Eq. 6 drives on the robot) are only as sharp as its drawn-move error says. "
    )


def slowest_text(runs, limit) -> str:
    """A sentence on the robot x navigation-unit pair with the most ticks per run (from the runs)."""
    ticks = defaultdict(list)
    for r in runs:
        ticks[r["robot"], _grid(r["navigation_grid"])].append(r["ticks"])
    if not ticks:
        return ""
    medians = {k: float(np.median(v)) for k, v in ticks.items()}
    at_limit = [k for k, m in medians.items() if m >= limit]
    if at_limit:
        return (
            f" {len(at_limit)} of the {len(medians)} robot x navigation-unit pairs have a median of {limit} ticks per "
            "run, the tick limit: most of their runs end at the step limit, not at the goal."
        )
    (robot, grid), slowest = max(medians.items(), key=lambda kv: kv[1])
    typical = float(np.median(list(medians.values())))
    return (
        f" The slowest pair is the {robot} with the {size_name(grid)} unit: a median of {slowest:.0f} ticks per run "
        f"and at most {max(ticks[robot, grid])} (the limit is {limit}; the median pair takes {typical:.0f})."
    )
