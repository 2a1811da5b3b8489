"""The reproduction's document (docs/RESULTS.md): training, Tables 3-4 under both protocols, the robot tests
(Tables 5-14), the baselines, the paper's self-consistency checks, the headline and the discussion, from
what :mod:`sb3_mac.experiments.reproduction` measured; and the README's headline block.

A measurement a robot could not make (no ground truth) is None in a trial row and printed ``n/a``.
"""

from __future__ import annotations

import inspect
import math
import re
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from sb3_mac.experiments import paper
from sb3_mac.experiments import reproduction as rep
from sb3_mac.experiments.formatting import finite, fmt, mean, size_name
from sb3_mac.experiments.learners import algo_is_foster_ac
from sb3_mac.experiments.robot_trials import camera_budget, excess
from sb3_mac.experiments.runner import atomic_write
from sb3_mac.experiments.statistics import iqm_curve_ci, solved_fraction_ci
from sb3_mac.mac.controller import NAVIGATION_HYSTERESIS

#: The markers of the README's headline block.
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
    """Replace the README's headline block (between :data:`README_START` and :data:`README_END`) by
    ``headline``'s bullets; a README without the markers is left as it is.

    :param headline: the headline (its ``- `` lines are the bullets).
    :param readme: the README (default: ``README.md`` in the current directory, the repository's root).
    """
    readme = Path(readme)
    text = readme.read_text()
    if README_START in text and README_END in text:
        bullets = [f"  {line}" for line in headline.splitlines() if line.startswith("- ")]
        block = "\n".join(
            [
                README_START,
                *bullets,
                "  - All tables, figures and the discussion: [docs/RESULTS.md](docs/RESULTS.md).",
                README_END,
            ]
        )
        text = re.sub(re.escape(README_START) + ".*?" + re.escape(README_END), lambda _: block, text, flags=re.S)
        atomic_write(readme, text)


def report(plan, results, best, protocols, drawn, rows, cameras, navigations, pairs, baselines, figures):
    """The document's tables, its headline and its discussion: ``(tables, headline, discussion)``.

    :param plan: the :class:`~sb3_mac.experiments.reproduction.Plan`.
    :param results: every network's run result.
    :param best: the selected network per env and size.
    :param protocols: the selected networks' :class:`~sb3_mac.experiments.reproduction.ProtocolErrors`.
    :param drawn: drawn-move errors of the networks asked.
    :param rows: the robot trials' rows (:meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`).
    :param cameras: the camera units by grid.
    :param navigations: the navigation units by grid.
    :param pairs: the baselines' ``(camera, navigation)`` units by algorithm.
    :param baselines: the baselines' run results by ``(algo, role)``.
    :param figures: the folder the figures go into.
    """
    from sb3_mac.plotting import BarSeries, plot_grouped_bars

    lines: list[str] = []
    headline: list[str] = []
    checks = paper.consistency_checks()

    # ---- training
    lines += [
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
    fig_paths = {}
    for env_id, table_name, fig in (
        ("CameraGrid-v0", "Table 3", "Fig. 12"),
        ("NavigationGrid-v0", "Table 4", "Fig. 13"),
    ):
        sizes = plan.sizes[env_id]
        lines += [
            "",
            f"## {table_name} ({'camera' if env_id.startswith('Camera') else 'navigation'} unit, simulated), {fig}",
            "",
            "Error = wrong moves per test sample (a move is wrong if it does not reduce the Manhattan distance to the "
            "goal). Columns by protocol: **paper** = the paper's number (its protocol: evidently ceil(nx*ny/2) test "
            "starts, see the fit); **exhaustive** = ours over every non-goal start, one greedy episode each (no "
            f"sampling noise); **paper's protocol** = ours over random draws of ceil(nx*ny/2) distinct starts "
            f"({plan.draws} draws): mean, central 95% of draws, and the share of draws <= the paper's number. "
            "The selected network is the best of its size (lowest exhaustive error; ties to the lowest error with the "
            "network's own drawn moves, Eq. 6, seeded, which is what the robot tests drive, then to the lower gamma, "
            "seed); its drawn-move error is shown beside the greedy one. "
            f"All networks: IQM of the final exhaustive error over the {len(plan.gammas) * plan.seeds} networks of "
            "the size with its 95% stratified-bootstrap CI (rliable), and how many reached error 0 (Wilson 95%).",
            "",
            "| size | paper | paper as k/ceil(nx*ny/2) | ours, exhaustive | ours, paper's protocol | draws <= paper "
            "| selected (gamma, seed) | selected: drawn-move error | all networks: IQM error [CI] | error 0 [CI] | "
            + " | ".join(f"best at gamma {g}" for g in plan.gammas)
            + " |",
            "|---|---:|---|---:|---|---:|---|---:|---|---|" + "---:|" * len(plan.gammas),
        ]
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
            per_gamma = [min(results[n].final_error for n in nets if n.gamma == g) for g in plan.gammas]
            lines.append(
                f"| {size_name(grid)} | {printed} | {fit} | {p.exhaustive:.4f} (success {p.success_rate:.2f}) | "
                f"{p.mean:.4f} [{low:.4f}, {high:.4f}] | {p.share_at_most(float(printed)):.0%} | "
                f"{sel.gamma}, {sel.seed} | {drawn[sel]:.4f} | {ci_text(errors, 4)} | {zero}/{len(errors)} "
                f"[{solved.low:.2f}, {solved.high:.2f}] | " + " | ".join(f"{e:.4f}" for e in per_gamma) + " |"
            )
        at_most = sum(
            protocols[env_id, g].exhaustive <= float(paper.SIMULATED_ERROR[env_id][g])
            and protocols[env_id, g].interval()[1] <= float(paper.SIMULATED_ERROR[env_id][g])
            for g in sizes
        )
        worst_exh = max(protocols[env_id, g].exhaustive for g in sizes)
        worst_draw = max(protocols[env_id, g].interval()[1] for g in sizes)
        headline.append(
            f"- **{table_name}** ({env_id}): ours <= the paper's for {at_most}/{len(sizes)} sizes under both protocols "
            "(exhaustive, and 97.5% of the paper's-protocol draws); the best network of every size has exhaustive "
            "error <= "
            f"{worst_exh:.4f} and, under the paper's protocol, <= {worst_draw:.4f} in 97.5% of draws; the paper's "
            f"range is {min(float(v) for v in paper.SIMULATED_ERROR[env_id].values()):.4f}-"
            f"{max(float(v) for v in paper.SIMULATED_ERROR[env_id].values()):.4f}."
        )
        cats = [size_name(g) for g in sizes]
        ivals = [protocols[env_id, g].interval() for g in sizes]
        nets_err = {g: [results[n].final_error for n in results if n.env_id == env_id and n.grid == g] for g in sizes}
        iqm = {g: iqm_estimate(v) for g, v in nets_err.items()}
        series = [
            BarSeries("paper", [float(paper.SIMULATED_ERROR[env_id][g]) for g in sizes], hatch="//"),
            BarSeries("ours, exhaustive (best)", [protocols[env_id, g].exhaustive for g in sizes]),
            BarSeries(
                "ours, paper's protocol (best)",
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
        fig_paths[fig] = plot_grouped_bars(
            [(f"{table_name}: {env_id}", cats, series)], "wrong moves per sample", figures / name
        )
        lines += ["", f"![{fig}: {table_name}, ours beside the paper's]({name})"]

    # ---- camera test
    from mac_envs.robots import load_profile
    from sb3_mac.mac import CameraMapping
    from sb3_mac.mac.floors import pixel_floor

    cam_sizes = list(cameras)
    nav0 = min(navigations, key=lambda g: g[0] * g[1])
    by = defaultdict(list)
    for r in rows:
        key = (r["kind"], r["robot"], r["camera_algo"], tuple(r["camera_grid"]), tuple(r["navigation_grid"]))
        by[key].append(r)
    lines += [
        "",
        "## Tables 5-11: the camera test on the robots, Figs. 14-15",
        "",
        f"The landmark at {', '.join(map(str, plan.camera_angles))} deg (Table 5), {plan.camera_seeds} trials "
        "each (noise seeds); the camera starts with the landmark in view where the pan range allows; a trial "
        "succeeds when the landmark's centre is in the camera unit's goal node within the paper's 60 s (ticks = "
        "60 s x slew rate / step angle). Dist: pixel distance from the landmark's centre to the image centre, "
        "mean over all trials with the landmark in view (the paper's 'Error' row, which its text calls 'Dist'); "
        "S. error: over the successful trials, mean and IQM [95% CI]; pixel floor: the mean error at which an "
        "ideal unit stops, given the goal node and one step's image shift. Our units are the selected networks "
        "of Table 3 (FosterAC, paper defaults), the same files on every robot.",
    ]
    s_error_ok = {}
    for robot in plan.robots:
        profile = load_profile(robot)
        cam = profile.camera
        summary = paper.CAMERA_SUMMARY.get(robot)
        lines += [
            "",
            f"### {robot} ({cam.image_size[0]}x{cam.image_size[1]} px, budget {camera_budget(profile)} ticks)"
            + (f" beside {summary['name']}" if summary else " (no paper table: the third robot)"),
            "",
            "| camera unit | successes | within +-90 deg | Dist (px) | S. error mean (px) | S. error IQM [CI] "
            "| pixel floor (px) | paper Error | paper S. error | S. error <= paper |",
            "|---|---|---|---:|---:|---|---:|---:|---:|---|",
        ]
        dist_means, s_means = [], []
        for g in cam_sizes:
            trials = by["camera", robot, "foster_ac", g, nav0]
            ok = [r for r in trials if r["success"]]
            inside = [r for r in trials if abs(r["angle"]) <= 90]
            floor = pixel_floor(
                CameraMapping.from_profile(profile, g), (cam.pixels_per_pan_step, cam.pixels_per_tilt_step)
            )
            dist = mean(r["pixel_error"] for r in trials)
            s_err = mean(r["pixel_error"] for r in ok)
            p_err = summary["error"].get(g, "-") if summary else "-"
            p_s = summary["s_error"].get(g, "-") if summary else "-"
            verdict = ("yes" if s_err <= float(p_s) else "no") if p_s != "-" and not math.isnan(s_err) else "-"
            if verdict != "-":
                s_error_ok[robot, g] = verdict == "yes"
            lines.append(
                f"| {size_name(g)} | {len(ok)}/{len(trials)} | {sum(r['success'] for r in inside)}/{len(inside)} | "
                f"{fmt(dist)} | {fmt(s_err)} | {ci_text([r['pixel_error'] for r in ok])} | {fmt(floor)} | {p_err} | "
                f"{p_s} | {verdict} |"
            )
            dist_means.append(dist)
            s_means.append(s_err)
        # per bearing, like Tables 6/7/9/10, for the paper's two detailed sizes
        detailed = {t.grid: t for t in paper.TRIAL_TABLES if t.robot == robot}
        for g in [g for g in cam_sizes if g in ((5, 5), (20, 20))]:
            t = detailed.get(g)
            lines += [
                "",
                f"Per bearing, camera unit {size_name(g)}" + (f" (beside {t.name})" if t else "") + ":",
                "",
                "| bearing (deg) | successes | Dist per trial (px) | mean | paper: Suc | paper: Dist | paper: Avg |",
                "|---|---|---|---:|---|---|---:|",
            ]
            for angle in plan.camera_angles:
                trials = sorted(
                    [r for r in by["camera", robot, "foster_ac", g, nav0] if r["angle"] == angle],
                    key=lambda r: r["seed"],
                )
                values = ", ".join(fmt(r["pixel_error"]) for r in trials)
                pt = t and angle in t.dist
                lines.append(
                    f"| {angle} | {sum(r['success'] for r in trials)}/{len(trials)} | {values} | "
                    f"{fmt(mean(r['pixel_error'] for r in trials))} | "
                    + (
                        f"{''.join('Y' if s else 'N' for s in t.success[angle])} | "
                        f"{', '.join(f'{d:g}' for d in t.dist[angle])} | {t.row_avg[angle]} |"
                        if pt
                        else "- | - | - |"
                    )
                )
        name = f"fig14-15_camera_test_{robot}.png"
        series = [BarSeries("ours: Dist", dist_means), BarSeries("ours: S. error", s_means)]
        if summary:
            series = [
                BarSeries(
                    f"paper ({summary['name']}): Error", [float(summary["error"][g]) for g in cam_sizes], hatch="//"
                ),
                BarSeries(
                    f"paper ({summary['name']}): S. error",
                    [float(summary["s_error"][g]) for g in cam_sizes],
                    hatch="\\\\",
                ),
                *series,
            ]
        plot_grouped_bars(
            [(f"camera test on {robot}", [size_name(g) for g in cam_sizes], series)], "pixels", figures / name
        )
        lines += ["", f"![camera test on {robot}]({name})"]
    if s_error_ok:
        headline.append(
            f"- **Tables 8 and 11** (camera test): our S. error is <= the paper's for "
            f"{sum(s_error_ok.values())}/{len(s_error_ok)} robot x size cells at the paper's image sizes."
        )

    # ---- MAC test
    nav_sizes = list(navigations)
    lines += [
        "",
        "## Tables 12-14: the full MAC test on the robots, Figs. 16-17",
        "",
        f"Start orientations {', '.join(map(str, plan.orientations))} deg (Table 12), {plan.mac_seeds} trial(s) "
        f"each (the paper's cells are means of 25 trials: 5 orientations x 5), tick limit {plan.max_steps}; "
        "the navigation unit's moves drawn from its policy (Eq. 6 and Table 1's roulette wheel, the paper's "
        "action selection; seeded per trial). "
        "Final distance: the robot's front to the landmark (cm), mean over the trials of a cell (the paper's "
        "measure). Goal entry: the robot's goal-entry distance for the navigation grid (the distance at which "
        "the centred landmark first maps into the goal node, bounded below by collision and occlusion).",
    ]
    goal_entry_ok = {}
    for robot in plan.robots:
        ptable = paper.MAC_TABLES.get(robot)
        lines += [
            "",
            f"### {robot}" + (f" beside {ptable['name']}" if ptable else " (no paper table: the third robot)"),
            "",
            "Mean final distance (cm), ours" + (" / paper" if ptable else "") + "; reached runs in brackets:",
            "",
            "| navigation \\ camera | " + " | ".join(size_name(c) for c in cam_sizes) + " |",
            "|---|" + "---|" * len(cam_sizes),
        ]
        cells = {}
        for n in nav_sizes:
            out = []
            for c in cam_sizes:
                trials = by["mac", robot, "foster_ac", c, n]
                cells[n, c] = mean(r["final_distance_cm"] for r in trials)
                reached = sum(r["status"] == "reached" for r in trials)
                out.append(
                    f"{fmt(cells[n, c])}"
                    + (f" / {ptable['cm'][n, c]}" if ptable else "")
                    + f" ({reached}/{len(trials)})"
                )
            lines.append(f"| {size_name(n)} | " + " | ".join(out) + " |")
        lines += [
            "",
            "Per navigation unit, pooled over the camera units: goal-entry distance, final distance IQM [95% CI], "
            f"excess (final minus goal entry), ticks per run (median and most, of the limit {plan.max_steps}), and "
            "whether every run ended within 2 cm of the goal-entry distance:",
            "",
            "| navigation | goal entry (cm) | final IQM [CI] (cm) | mean excess (cm) | worst excess (cm) | ticks "
            "median / most | reached | within 2 cm of goal entry |",
            "|---|---:|---|---:|---:|---:|---|---|",
        ]
        for n in nav_sizes:
            trials = [r for c in cam_sizes for r in by["mac", robot, "foster_ac", c, n]]
            excesses = [excess(r) for r in trials]
            within = all(e is not None and e <= 2.0 for e in excesses)
            if n[0] * n[1] >= 63:
                goal_entry_ok[robot, n] = within
            lines.append(
                f"| {size_name(n)} | {fmt(mean(r['goal_entry_cm'] for r in trials))} | "
                f"{ci_text([r['final_distance_cm'] for r in trials])} | {fmt(mean(excesses))} | "
                f"{fmt(max(finite(excesses), default=math.nan))} | {np.median([r['ticks'] for r in trials]):.0f} / "
                f"{max(r['ticks'] for r in trials)} | {sum(r['status'] == 'reached' for r in trials)}/{len(trials)} "
                f"| {'yes' if within else 'no'} |"
            )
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
                f"ours on {robot}",
                [size_name(n) for n in nav_sizes],
                [BarSeries(f"camera {size_name(c)}", [cells[n, c] for n in nav_sizes]) for c in cam_sizes],
            )
        )
        plot_grouped_bars(
            panels, "final distance (cm), by navigation unit", figures / name, f"full MAC test on {robot}"
        )
        lines += ["", f"![full MAC test on {robot}]({name})"]
    if goal_entry_ok:
        headline.append(
            f"- **Tables 13-14** (full MAC test, {len(plan.robots)} robots): every run ends within 2 cm of the "
            f"robot's goal-entry distance for {sum(goal_entry_ok.values())}/{len(goal_entry_ok)} robot x "
            "navigation-unit pairs of 9x7 and larger."
        )

    # ---- baselines
    if pairs:
        lines += [
            "",
            "## Baselines: PPO and DQN units in the same MAC controller",
            "",
            "Units trained with our zoo configs on CameraGrid-v0 20x20 and NavigationGrid-v0 21x21 (up to the config's "
            f"budget, stopped once solved and confirmed at the next check, every {rep.BASELINE_EVAL_FREQ:,} steps), "
            "seed 0, in the same controller and the same trials as FosterAC's 20x20 / 21x21 units above.",
            "",
            "| robot | units | grid error (camera / navigation) | camera test: successes | S. error (px) | "
            "MAC: reached | final (cm) | excess over goal entry (cm) |",
            "|---|---|---|---|---:|---|---:|---:|",
        ]
        c20, n21 = rep.BASELINE_GRIDS["CameraGrid-v0"], rep.BASELINE_GRIDS["NavigationGrid-v0"]
        for robot in plan.robots:
            entries = [(algo, pair[0].grid, pair[1].grid, algo) for algo, pair in pairs.items()]
            if c20 in cameras and n21 in navigations:
                entries.insert(0, ("foster_ac", c20, n21, "FosterAC (selected)"))
            for algo, cg, ng, label in entries:
                cam_trials = by["camera", robot, algo, cg, nav0 if algo_is_foster_ac(algo) else ng]
                mac_trials = [r for r in by["mac", robot, algo, cg, ng]][: len(plan.orientations) * plan.mac_seeds]
                ok = [r for r in cam_trials if r["success"]]
                if algo_is_foster_ac(algo):
                    errs = (best["CameraGrid-v0", cg], best["NavigationGrid-v0", ng])
                    grid_err = f"{results[errs[0]].final_error:.4f} / {results[errs[1]].final_error:.4f}"
                else:
                    grid_err = (
                        f"{baselines[algo, 'camera'].final_error:.4f} / {baselines[algo, 'navigation'].final_error:.4f}"
                    )
                lines.append(
                    f"| {robot} | {label} | {grid_err} | {len(ok)}/{len(cam_trials)} | "
                    f"{fmt(mean(r['pixel_error'] for r in ok))} | "
                    f"{sum(r['status'] == 'reached' for r in mac_trials)}/{len(mac_trials)} | "
                    f"{fmt(mean(r['final_distance_cm'] for r in mac_trials))} | "
                    f"{fmt(mean(excess(r) for r in mac_trials))} |"
                )

    # ---- the paper's own consistency
    bad = [c for c in checks if not c.consistent]
    lines += [
        "",
        "## The paper's numbers checked against themselves",
        "",
        f"{len(checks)} checks of the paper's tables against their own entries and against what the text says of "
        f"them (`sb3_mac/experiments/paper.py`, computed from the transcribed tables); {len(bad)} fail:",
        "",
        "| where | what | printed / claimed | computed from the paper's own numbers |",
        "|---|---|---|---|",
    ]
    for c in bad:
        lines.append(f"| {c.table} | {c.what} | {c.printed} | {c.computed} |")
    agree = defaultdict(int)
    for c in checks:
        agree[c.table] += c.consistent
    lines += [
        "",
        f"The other {len(checks) - len(bad)} checks agree: "
        + ", ".join(f"{table} {n}/{sum(c.table == table for c in checks)}" for table, n in agree.items() if n)
        + ".",
    ]
    headline.append(
        f"- **The paper's tables**: {len(bad)} of {len(checks)} self-consistency checks fail (listed in the document)."
    )
    return "\n".join(lines) + "\n", "## Headline\n\n" + "\n".join(headline), discussion(plan, protocols, rows, bad)


def discussion(plan, protocols, rows, bad) -> str:
    """The document's discussion section, from the measurements.

    :param plan: the plan.
    :param protocols: the selected networks' protocol errors.
    :param rows: the robot trials' rows.
    :param bad: the paper's failed consistency checks.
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
    goal_entries = defaultdict(list)
    for r in rows:
        if r["kind"] == "mac" and algo_is_foster_ac(r["camera_algo"]):
            goal_entries[r["robot"], tuple(r["navigation_grid"])].append(r["goal_entry_cm"])
    goal_entry_text = "; ".join(
        f"{robot} "
        + ", ".join(f"{size_name(n)} {fmt(mean(v))}" for (rb, n), v in sorted(goal_entries.items()) if rb == robot)
        for robot in plan.robots
    )
    spread = {k: (p.interval()[1] - p.interval()[0]) for k, p in protocols.items()}
    widest = max(spread, key=spread.get)
    protocol = (
        f"**Test-start protocol.** {fits} of the paper's 12 simulated errors are a whole number of wrong moves over "
        "ceil(nx*ny/2) starts, so the paper evidently tested about half of the nodes; its camera 33x25 figure fits "
        "no such count. A random half is a noisy measure: over our draws, the widest central 95% range of the best "
        f"networks is {spread[widest]:.4f} ({widest[0]} {size_name(widest[1])}). We report the exhaustive error over "
        "every start (exact) beside the paper's protocol (mean and spread over draws); with one reported draw per "
        "network, as in the paper, the best-of-15 selection also picks up that noise."
    )
    rates = (
        "**Learning rates.** The paper gives none. FosterAC's class defaults are what we train: "
        + ", ".join(f"{k} = {v}" for k, v in defaults.items())
        + " (gamma overridden per run); winner-take-all place cells (the node of the highest firing rate acts)."
    )
    lost = (
        "**Lost-landmark update.** The paper: an action that would lose the landmark is not executed and its "
        "weight is decreased by 0.1. Ours: not executed, its actor weights lowered by lost_penalty = "
        f"{defaults['lost_penalty']} times the firing rate (1 at the winning node in winner mode), and the move "
        "counts as wrong in the error. The MAC controller applies the same veto at run time."
    )
    goal_entry_para = (
        "**Goal-entry distances.** The full MAC test stops once the landmark's direction maps into the navigation "
        "unit's goal node, so "
        "the closest approach is set by the robot's camera height, tilt range and body and by the grid; mean "
        f"goal-entry distances (cm): {goal_entry_text}. A final distance is only comparable with the paper's "
        "against that distance."
    )
    mac = [r for r in rows if r["kind"] == "mac" and algo_is_foster_ac(r["camera_algo"])]
    large = [r for r in mac if r["navigation_grid"][0] * r["navigation_grid"][1] >= 9 * 7]
    misses = [r for r in large if excess(r) is None or excess(r) > 2.0]
    statuses = defaultdict(int)
    for r in misses:
        statuses[r["status"]] += 1
    shortfall = (
        "**The full MAC test.** With the navigation units of 9x7 and larger, "
        f"{len(large) - len(misses)}/{len(large)} runs ended within 2 cm of the robot's goal-entry distance ("
        + "; ".join(
            f"{robot} {sum(r['robot'] == robot for r in large) - sum(r['robot'] == robot for r in misses)}/"
            f"{sum(r['robot'] == robot for r in large)}"
            for robot in plan.robots
        )
        + ")"
        + (
            "; the others ended "
            + ", ".join(f"{n} {status}" for status, n in sorted(statuses.items()))
            + " or short of the goal-entry distance"
            if misses
            else ""
        )
        + ". Four things matter there. The navigation unit's moves are drawn from its policy (Eq. 6, the paper's "
        "action selection): in Table 2 'backward' ties with the rotation towards the landmark, so a greedy grid "
        "policy may back away on a robot. Its drawn moves must be sharp far from the goal too, which a greedy "
        "error of 0 does not show: hence the selection's tie-break on the drawn-move error (Table 4 lists the "
        "selected gamma and that error; what the actor learns d moves out scales with gamma^d). And the navigation "
        "node is the landmark's direction, the head's angles corrected by the landmark's pixel offset: a camera "
        "slewing one step per tick lags a turning base, and on the head's angles alone a unit keeps turning past "
        "the landmark. Last, the unit's node changes with hysteresis (the controller's navigation_hysteresis, "
        f"{NAVIGATION_HYSTERESIS} node widths past a node's edge): a translation moves the landmark's direction only a "
        "little per tick, and a unit that resolves Table 2's tie by backing away would otherwise flip a node at a "
        "column edge back and forth (driving on pushes the landmark off-centre, backing away brings it back) for "
        "hundreds of ticks." + slowest_text(large, plan.max_steps)
    )
    beyond = (
        "**What we can show that the paper could not.** Exhaustive evaluation (no sampling noise), every network "
        "of the grid with seeds and bootstrap CIs (not only the best one), a third robot from a profile file "
        "alone, and PPO/DQN units in the same controller."
    )
    inconsistencies = [
        f"**The paper's inconsistencies.** {len(bad)} of the checks in the previous section fail, in "
        + ", ".join(sorted({c.table for c in bad}, key=lambda t: [int(x) for x in re.findall(r"\d+", t)]))
        + ": each row there states what the paper prints and what its own numbers give.",
    ]
    body = [protocol, rates, lost, goal_entry_para, shortfall, beyond]
    return "## Discussion\n\n" + "\n\n".join(body) + "\n\n" + "\n".join(inconsistencies) + "\n"


def slowest_text(runs, limit) -> str:
    """A sentence on the robot x navigation-unit pair with the most ticks per run (from the runs)."""
    ticks = defaultdict(list)
    for r in runs:
        ticks[r["robot"], tuple(r["navigation_grid"])].append(r["ticks"])
    if not ticks:
        return ""
    medians = {k: float(np.median(v)) for k, v in ticks.items()}
    (robot, grid), slowest = max(medians.items(), key=lambda kv: kv[1])
    typical = float(np.median(list(medians.values())))
    return (
        f" The slowest pair is the {robot} with the {size_name(grid)} unit: a median of {slowest:.0f} ticks per run "
        f"and at most {max(ticks[robot, grid])} (the limit is {limit}; the median pair takes {typical:.0f})."
    )
