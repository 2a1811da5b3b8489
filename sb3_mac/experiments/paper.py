"""The numbers of Muse & Wermter (2009), Tables 2-14 and Fig. 10's caption, transcribed as data, and checks of
their consistency.

Everything here is the paper's, entry for entry (``None`` nowhere: every table is complete).
:func:`consistency_checks` recomputes what the paper's tables say of themselves (row averages,
"average error from all trials", the summary tables against the trial tables, the claims the
text and the captions make about a table) and reports each as a :class:`Check`, so a document states the
paper's inconsistencies from its own numbers, not from a hand-typed conclusion.

Two kinds of check (:attr:`Check.kind`):

- ``"defect"``: the paper against itself. Each names the independent defect it tests (:attr:`Check.defect`):
  one defect can fail several checks (the Aibo's all-trials average, divided by the 25 successful trials
  instead of all 35, fails in Tables 9 and 10 and again in Table 11), and :func:`independent_defects` counts it
  once.
- ``"protocol guess"``: our guess at the paper's test protocol (its simulated errors are whole numbers of wrong
  moves over ceil(nx*ny/2) starts). A miss there is a miss of our guess, not a defect of the paper.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mac_envs.contract import CAMERA_GRIDS as CAMERA_SIZES
from mac_envs.contract import NAVIGATION_GRIDS as NAVIGATION_SIZES
from mac_envs.contract import PAPER_GAMMAS as GAMMAS  # noqa: F401 (re-exported: the paper's gammas)
from sb3_mac.experiments.formatting import size_name

SEEDS = 5
#: Table 5 (camera test) and Table 12 (full MAC test): the landmark's bearing / the start orientation (deg).
CAMERA_TEST_ANGLES = (-120, -90, -45, 0, 45, 90, 120)
MAC_TEST_ORIENTATIONS = (-90, -45, 0, 45, 90)
#: The text before Table 5: "the landmark was placed in one of nine starting locations, shown in Table 5".
CAMERA_TEST_LOCATIONS_IN_TEXT = 9

#: Tables 3 and 4: the best network's "Error" (wrong moves per test sample), as printed.
TABLE_3 = dict(zip(CAMERA_SIZES, ("0.0769", "0.0938", "0.18", "0.0991", "0.125", "0.0779")))
TABLE_4 = dict(zip(NAVIGATION_SIZES, ("0.1538", "0.1875", "0.1639", "0.1892", "0.19", "0.0799")))
SIMULATED_ERROR = {"CameraGrid-v0": TABLE_3, "NavigationGrid-v0": TABLE_4}

#: Table 2 ("Rules incorporated into the simulator for the training of the navigation control network"): the
#: camera's move per base action and landmark side.
TABLE_2 = {
    ("forward", "left"): "pan left",
    ("forward", "ahead"): "tilt down",
    ("forward", "right"): "pan right",
    ("backward", "left"): "pan right",
    ("backward", "ahead"): "tilt up",
    ("backward", "right"): "pan left",
    ("left", "left"): "pan right",
    ("left", "ahead"): "pan right",
    ("left", "right"): "pan right",
    ("right", "left"): "pan left",
    ("right", "ahead"): "pan left",
    ("right", "right"): "pan left",
}
#: The text before Table 2 on moving forward: "With the landmark to the left, when the robot moved forward the
#: camera needs to pan left [...] With the landmark to the right, the camera needs to pan right when the agent
#: moved forward".
FORWARD_IN_TEXT = {"left": "pan left", "right": "pan right"}
#: Fig. 10's caption on moving forward: "if the landmark is to the left of the robot, moving forward causes the
#: camera to pan to the right. If the landmark is to the right, moving the robot forward causes the camera to pan
#: to the left."
FORWARD_IN_FIG_10_CAPTION = {"left": "pan right", "right": "pan left"}


@dataclass(frozen=True)
class TrialTable:
    """A camera-test table of trials (Tables 6, 7, 9, 10): five trials per bearing, as printed.

    :param name: e.g. ``"Table 6"``.
    :param robot: ``"peoplebot"`` or ``"aibo"``.
    :param grid: the camera network's size.
    :param success: per bearing, the five trials' "Suc" (True for Y).
    :param dist: per bearing, the five trials' "Dist" (px).
    :param row_avg: per bearing, the printed "Avg".
    :param all_trials: the printed "Average error from all trials".
    :param successful: the printed "Average error from successful trials".
    """

    name: str
    robot: str
    grid: tuple[int, int]
    success: Mapping[int, tuple[bool, ...]]
    dist: Mapping[int, tuple[float, ...]]
    row_avg: Mapping[int, str]
    all_trials: str
    successful: str


def _trials(name: str, robot: str, grid: tuple[int, int], rows: str, all_trials: str, successful: str) -> TrialTable:
    """A trial table from its printed rows, one per bearing of Table 5: five Dist values, then ``|`` and the Avg.
    Every trial at +-120 deg is N and every other Y, in all four tables."""
    parsed = [line.split("|") for line in rows.strip().splitlines()]
    dist = {a: tuple(float(x) for x in d.split()) for a, (d, _) in zip(CAMERA_TEST_ANGLES, parsed)}
    return TrialTable(
        name,
        robot,
        grid,
        {a: tuple(a not in (-120, 120) for _ in d) for a, d in dist.items()},
        dist,
        {a: avg.strip() for a, (_, avg) in zip(CAMERA_TEST_ANGLES, parsed)},
        all_trials,
        successful,
    )


#: Table 7's rows; Table 10 (another robot) prints exactly these 35 values again, entry for entry.
_TABLE_7_ROWS = """
40 43 40 50 45 | 43.6
9 13 12 12 8 | 10.8
3 4 5 4 7 | 4.6
3 8 7 5 6 | 5.8
3 6 5 4 7 | 5
6 8 7 5 5 | 6.2
50 46 55 47 49 | 49.4
"""
TABLE_6 = _trials(
    "Table 6",
    "peoplebot",
    (5, 5),
    """
    49 45 50 46 47 | 47.4
    29 32 31 31 35 | 31.6
    27 32 32 33 31 | 31
    24 33 31 21 33 | 28.4
    31 33 26 36 31 | 31.4
    21 26 24 36 33 | 28
    47 44 48 47 52 | 47.6
    """,
    "35.0571",
    "30.08",
)
TABLE_7 = _trials(
    "Table 7",
    "peoplebot",
    (20, 20),
    _TABLE_7_ROWS,
    "17.9143",
    "6.48",
)
TABLE_9 = _trials(
    "Table 9",
    "aibo",
    (5, 5),
    """
    46 45 50 46 47 | 46.8
    29 32 31 31 35 | 31.6
    27 32 32 33 31 | 31
    24 33 31 21 33 | 28.4
    31 33 26 36 31 | 31.4
    21 26 24 27 33 | 26.2
    47 44 48 47 51 | 47.4
    """,
    "48.56",
    "29.72",
)
TABLE_10 = _trials(
    "Table 10",
    "aibo",
    (20, 20),
    _TABLE_7_ROWS,
    "25.08",
    "6.48",
)
TRIAL_TABLES = (TABLE_6, TABLE_7, TABLE_9, TABLE_10)

#: Tables 8 (PeopleBot) and 11 (Aibo): per camera size, "Error" (all trials; the text calls it "Dist")
#: and "S. error" (successful trials), in px.
CAMERA_SUMMARY = {
    "peoplebot": {
        "name": "Table 8",
        "error": dict(zip(CAMERA_SIZES, ("35.1", "23.7", "29.3", "23.8", "17.9", "22.4"))),
        "s_error": dict(zip(CAMERA_SIZES, ("30.1", "16.6", "19.2", "16", "6.5", "14"))),
    },
    "aibo": {
        "name": "Table 11",
        "error": dict(zip(CAMERA_SIZES, ("48.6", "33.1", "41.5", "33.4", "25.1", "31.8"))),
        "s_error": dict(zip(CAMERA_SIZES, ("29.7", "16.6", "19.2", "16", "6.5", "14.5"))),
    },
}


def _mac_table(rows) -> dict[tuple[tuple[int, int], tuple[int, int]], str]:
    """{(navigation size, camera size): printed mean final distance (cm)}."""
    return {(n, c): value for n, row in zip(NAVIGATION_SIZES, rows) for c, value in zip(CAMERA_SIZES, row.split())}


#: Tables 13 (PeopleBot) and 14 (Aibo): the mean final distance (cm), rows navigation, columns camera.
MAC_TABLES = {
    "peoplebot": {
        "name": "Table 13",
        "cm": _mac_table(
            [
                "30.4 33.8 33.6 34.08 33.88 35",
                "2.64 2.76 2.72 2.52 3.04 2.36",
                "1.8 0.76 1.12 0.96 1.12 1.04",
                "0.08 0.08 0.08 0.04 0.08 0.04",
                "0 0 0 0 0 0",
                "0 0 0 0 0 0",
            ]
        ),
    },
    "aibo": {
        "name": "Table 14",
        "cm": _mac_table(
            [
                "15.48 14.68 13.56 14.36 13.28 15.04",
                "10.52 10.48 10.08 10.4 10.64 10.44",
                "10.72 10.36 10.68 10.12 10.52 10.52",
                "8.16 8.16 8.16 8.16 7.92 8.08",
                "10.08 10.16 10.16 9.88 10.16 9.96",
                "8.28 8.04 8 8.32 8.08 8.56",
            ]
        ),
    },
}
#: What the text says of Tables 13-14: navigation units larger than 5x5 bring the PeopleBot within 5 cm
#: and the Aibo within 11 cm of the landmark.
MAC_TEXT_BOUND_CM = {"peoplebot": 5.0, "aibo": 11.0}
#: What the text says of Tables 3 and 4: "all errors being within 0.1 of each other" (camera), "within 0.12"
#: (navigation), and "no network produced results worse than making one wrong move for every five test samples".
SIMULATED_TEXT_SPREAD = {"CameraGrid-v0": 0.1, "NavigationGrid-v0": 0.12}
SIMULATED_TEXT_WORST = 0.2


def decimals(printed: str) -> int:
    """How many decimals a printed number carries."""
    return len(printed.split(".")[1]) if "." in printed else 0


def rounds_to(value: float, printed: str) -> bool:
    """Whether ``value``, rounded to as many decimals as ``printed`` shows, is the printed number."""
    return abs(value - float(printed)) <= 0.5 * 10 ** -decimals(printed) + 1e-12


def half_nodes(grid: Sequence[int]) -> int:
    """ceil(nx * ny / 2): the number of test starts the paper's errors imply (about half of the nodes)."""
    return math.ceil(grid[0] * grid[1] / 2)


def fitting_numerator(printed: str, denominator: int) -> int | None:
    """The k for which k / denominator rounds to the printed number, or None if none does."""
    k = round(float(printed) * denominator)
    return k if rounds_to(k / denominator, printed) else None


def smallest_fitting_denominator(printed: str, largest: int = 5000) -> tuple[int, int]:
    """The smallest n (and its k) for which some k / n rounds to the printed number."""
    for n in range(1, largest + 1):
        k = fitting_numerator(printed, n)
        if k is not None:
            return k, n
    raise ValueError(f"no k/n with n <= {largest} rounds to {printed}")


@dataclass(frozen=True)
class Check:
    """One of the paper's numbers (or claims) against what its own other numbers give.

    :param table: where, e.g. ``"Table 9"``.
    :param what: what is checked.
    :param printed: what the paper prints (or claims).
    :param computed: what its own numbers give.
    :param consistent: whether the two agree (to the printed precision).
    :param defect: the independent defect the check tests (several checks can test one defect).
    :param kind: ``"defect"`` (the paper against itself) or ``"protocol guess"`` (our guess at its protocol).
    """

    table: str
    what: str
    printed: str
    computed: str
    consistent: bool
    defect: str = ""
    kind: str = "defect"


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


def trial_table_checks(table: TrialTable) -> list[Check]:
    """A trial table's row averages and its two overall averages against its own trials."""
    checks = []
    for angle in CAMERA_TEST_ANGLES:
        mean = _mean(table.dist[angle])
        checks.append(
            Check(
                table.name,
                f"row {angle} deg: Avg",
                table.row_avg[angle],
                f"{mean:.4g}",
                rounds_to(mean, table.row_avg[angle]),
                f"{table.name}: the row average at {angle} deg",
            )
        )
    every = [d for a in CAMERA_TEST_ANGLES for d in table.dist[a]]
    ok = [d for a in CAMERA_TEST_ANGLES for d, s in zip(table.dist[a], table.success[a]) if s]
    rows = _mean([float(table.row_avg[a]) for a in CAMERA_TEST_ANGLES])
    checks.append(
        Check(
            table.name,
            f"average error from all trials (mean of the {len(every)} trials; of the printed row averages: {rows:.4f})",
            table.all_trials,
            f"{_mean(every):.4f}" + _over_successes(every, ok, table.all_trials),
            rounds_to(_mean(every), table.all_trials),
            _all_trials_defect(table.name, every, ok, table.all_trials),
        )
    )
    checks.append(
        Check(
            table.name,
            f"average error from successful trials (mean of the {len(ok)} Y trials)",
            table.successful,
            f"{_mean(ok):.4f}",
            rounds_to(_mean(ok), table.successful),
            f"{table.name}: the average error from successful trials",
        )
    )
    return checks


#: The defect of an all-trials average that is the sum of every trial over the successful trials' count.
OVER_SUCCESSES = "the Aibo's 'average error from all trials' is the sum of all 35 trials over the 25 successful ones"


def _divided_by_successes(every: Sequence[float], ok: Sequence[float], printed: str) -> bool:
    return not rounds_to(_mean(every), printed) and rounds_to(sum(every) / len(ok), printed)


def _over_successes(every: Sequence[float], ok: Sequence[float], printed: str) -> str:
    """`` (= sum / 25 ...)`` where the printed number is the sum over the successful trials' count."""
    if not _divided_by_successes(every, ok, printed):
        return ""
    return f"; the printed value is their sum {sum(every):g} / {len(ok)} = {sum(every) / len(ok):.4f}"


def _all_trials_defect(name: str, every: Sequence[float], ok: Sequence[float], printed: str) -> str:
    return OVER_SUCCESSES if _divided_by_successes(every, ok, printed) else f"{name}: the average error from all trials"


def identical_entries(a: TrialTable, b: TrialTable) -> int:
    """How many of the 35 trial values two tables share, position for position."""
    return sum(x == y for angle in CAMERA_TEST_ANGLES for x, y in zip(a.dist[angle], b.dist[angle]))


def consistency_checks() -> list[Check]:
    """Every check of the paper's tables against its own numbers and its own text (see the module docstring)."""
    checks: list[Check] = []
    # Tables 3-4: the test-start protocol the numbers imply, and the text's claims about them.
    for env_id, table, name in (("CameraGrid-v0", TABLE_3, "Table 3"), ("NavigationGrid-v0", TABLE_4, "Table 4")):
        for grid, printed in table.items():
            n = half_nodes(grid)
            k = fitting_numerator(printed, n)
            if k is not None:
                computed = f"{k}/{n} = {k / n:.4f}"
            else:
                k2, n2 = smallest_fitting_denominator(printed)
                computed = f"no k/{n} fits (nearest {round(float(printed) * n)}/{n}); smallest fit {k2}/{n2}"
            checks.append(
                Check(
                    name,
                    f"{size_name(grid)}: a whole number of wrong moves over ceil(nx*ny/2) starts",
                    printed,
                    computed,
                    k is not None,
                    "our guess at the test protocol (ceil(nx*ny/2) test starts)",
                    "protocol guess",
                )
            )
        values = [float(v) for v in table.values()]
        spread = SIMULATED_TEXT_SPREAD[env_id]
        checks.append(
            Check(
                name,
                "text: all errors within this of each other",
                f"{spread}",
                f"max - min = {max(values) - min(values):.4f}",
                max(values) - min(values) <= spread,
                f"{name}: the text's claim that all errors are within {spread} of each other",
            )
        )
        checks.append(
            Check(
                name,
                "text: no network worse than one wrong move per five samples",
                f"< {SIMULATED_TEXT_WORST}",
                f"worst {max(values):.4f}",
                max(values) < SIMULATED_TEXT_WORST,
                f"{name}: the text's claim of at most one wrong move per five samples",
            )
        )
    checks.append(
        Check(
            "Table 5",
            "text: the number of starting locations",
            f"{CAMERA_TEST_LOCATIONS_IN_TEXT}",
            f"{len(CAMERA_TEST_ANGLES)} listed",
            CAMERA_TEST_LOCATIONS_IN_TEXT == len(CAMERA_TEST_ANGLES),
            "Table 5: the text's nine starting locations against the seven listed",
        )
    )
    # Tables 6, 7, 9, 10 against themselves.
    for table in TRIAL_TABLES:
        checks += trial_table_checks(table)
    # Repeated trial tables across robots.
    for a, b in ((TABLE_7, TABLE_10), (TABLE_6, TABLE_9)):
        same = identical_entries(a, b)
        checks.append(
            Check(
                f"{b.name} vs {a.name}",
                f"trial values shared position for position ({a.robot} vs {b.robot})",
                "independent trials on another robot",
                f"{same}/35 identical",
                same < 30,
                f"{b.name} ({b.robot}) repeats {a.name}'s trials ({a.robot})",
            )
        )
    # The summary tables (8, 11) against the trial tables.
    for table in TRIAL_TABLES:
        summary = CAMERA_SUMMARY[table.robot]
        every = _mean([d for a in CAMERA_TEST_ANGLES for d in table.dist[a]])
        ok = _mean([d for a in CAMERA_TEST_ANGLES for d, s in zip(table.dist[a], table.success[a]) if s])
        trials = [d for a in CAMERA_TEST_ANGLES for d in table.dist[a]]
        successes = [d for a in CAMERA_TEST_ANGLES for d, s in zip(table.dist[a], table.success[a]) if s]
        for key, value, label in (("error", every, "Error (all trials)"), ("s_error", ok, "S. error")):
            printed = summary[key][table.grid]
            defect = f"{summary['name']}: the {size_name(table.grid)} {label} against {table.name}"
            if key == "error" and _divided_by_successes(trials, successes, printed):
                defect = OVER_SUCCESSES
            checks.append(
                Check(
                    f"{summary['name']} vs {table.name}",
                    f"{size_name(table.grid)} {label}",
                    printed,
                    f"{value:.2f} from the trials" + _over_successes(trials, successes, printed),
                    rounds_to(value, printed),
                    defect,
                )
            )
    same = [
        g for g in CAMERA_SIZES if CAMERA_SUMMARY["peoplebot"]["s_error"][g] == CAMERA_SUMMARY["aibo"]["s_error"][g]
    ]
    checks.append(
        Check(
            "Table 11 vs Table 8",
            "S. error identical on the two robots (different cameras, 460x350 vs 172x143)",
            "independent measurements",
            f"identical for {len(same)}/6 sizes ({', '.join(map(size_name, same))})",
            len(same) <= 1,
            "Table 11's S. error repeats Table 8's (the PeopleBot's)",
        )
    )
    # Tables 13-14: 25 trials per cell, and the text's bounds.
    for robot, table in MAC_TABLES.items():
        cells = table["cm"]
        off = [
            f"{size_name(n)}/{size_name(c)} {v}"
            for (n, c), v in cells.items()
            if not math.isclose(float(v) * 25, round(float(v) * 25), abs_tol=1e-6)
        ]
        checks.append(
            Check(
                table["name"],
                "every cell a mean of 25 whole-cm trials (5 orientations x 5)",
                "mean of all tests",
                "all 36 cells are multiples of 0.04" if not off else f"not multiples of 0.04: {', '.join(off)}",
                not off,
                f"{table['name']}: cells that are not means of 25 whole-cm trials",
            )
        )
        bound = MAC_TEXT_BOUND_CM[robot]
        worst = max(float(v) for (n, _), v in cells.items() if n != NAVIGATION_SIZES[0])
        checks.append(
            Check(
                table["name"],
                "text: navigation units larger than 5x5 end within this (cm)",
                f"{bound}",
                f"worst {worst}",
                worst <= bound,
                f"{table['name']}: the text's bound of {bound} cm",
            )
        )
    # Fig. 10's caption against Table 2 and the text (moving forward with the landmark to one side).
    for side in ("left", "right"):
        caption, rule, text = FORWARD_IN_FIG_10_CAPTION[side], TABLE_2["forward", side], FORWARD_IN_TEXT[side]
        checks.append(
            Check(
                "Fig. 10",
                f"caption: moving forward with the landmark to the {side}, the camera",
                f"{caption} (caption)",
                f"{rule} (Table 2: Forward / {side.capitalize()}); {text} (the text before Table 2)",
                caption == rule == text,
                "Fig. 10's caption swaps the pan directions of Table 2 and the text for moving forward",
            )
        )
    return checks


def independent_defects(checks: Sequence[Check]) -> dict[str, list[Check]]:
    """The failing defect checks grouped by the independent defect they test (in the order first failed); the
    protocol-guess checks are left out (see the module docstring).

    :param checks: checks from :func:`consistency_checks`.
    """
    defects: dict[str, list[Check]] = {}
    for c in checks:
        if c.kind == "defect" and not c.consistent:
            defects.setdefault(c.defect or f"{c.table}: {c.what}", []).append(c)
    return defects
