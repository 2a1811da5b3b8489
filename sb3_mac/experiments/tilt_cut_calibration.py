"""The calibration of the paper's tilt cut (:data:`sb3_mac.mac.mappings.PAPER_TILT_CUT_EXPONENT`), from the paper's
Table 13 alone, and its test on Table 14, which it never saw.

The paper does not say how its navigation grid cuts the camera's tilt range into rows. Its absolute final
distances do constrain the cut: a full MAC run stops when the centred landmark's tilt first maps into the goal
row, so a robot's final distance is about its goal-entry distance (:func:`mac_envs.platform.goal_entry_distance_cm`
at the goal row's upper edge, :attr:`~sb3_mac.mac.mappings.NavigationMapping.goal_tilt_boundary_deg`). The
navigation mapping cuts the rows with a power law: row edges, counted from the lowest tilt, at fractions
``(k / ny) ** exponent`` of the range (1: equal rows, the uniform cut this project used before).

:func:`calibrate` takes the exponent on a grid (:data:`EXPONENTS`, 0.80 to 2.00 in steps of 0.01) that minimises
the squared difference between the PeopleBot profile's goal-entry distances and Table 13's row means (the mean over
the six camera sizes; the camera unit hardly changes a row) over the six navigation sizes: the *calibration*. The
same exponent's goal-entry distances on the Aibo profile beside Table 14's row means are a *test* (never fitted).
No power law fits every PeopleBot row: :class:`Calibration` keeps each row's residual.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sb3_mac.experiments import paper
from sb3_mac.experiments.formatting import size_name

#: The exponents tried (0.80, 0.81, ..., 2.00).
EXPONENTS = tuple(round(0.80 + 0.01 * i, 2) for i in range(121))
#: The calibration's grid step (a test holds the shipped exponent to the fit within it).
STEP = 0.01
#: The robot whose Table (13) calibrates the cut, and the robot whose Table (14) tests it.
CALIBRATION_ROBOT, TEST_ROBOT = "peoplebot", "aibo"


def goal_entry_cm(robot: str, grid: tuple[int, int], exponent: float, platform=None) -> float:
    """The robot's goal-entry distance (cm) for a navigation grid under the tilt cut of ``exponent``: the
    simulated robot's :meth:`~mac_envs.robots.SimulatedRobot.goal_entry_distance_cm` at the goal row's upper
    edge.

    :param robot: a shipped profile's name.
    :param grid: the navigation grid ``(nx, ny)``.
    :param exponent: the tilt cut's exponent (1: equal rows).
    :param platform: a platform spec to use instead of the profile's (the sensitivity table's modified specs);
        the landmark is the simulated world's.
    """
    from mac_envs.platform import goal_entry_distance_cm
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.mac.mappings import NavigationMapping

    profile = load_profile(robot)
    camera = profile.camera
    mapping = NavigationMapping(tuple(camera.pan_range_deg), tuple(camera.tilt_range_deg), grid, tilt_exponent=exponent)
    simulated = SimulatedRobot(profile)
    if platform is None:
        return float(simulated.goal_entry_distance_cm(mapping.goal_tilt_boundary_deg))
    landmark = simulated.world.landmark
    return float(
        goal_entry_distance_cm(platform, mapping.goal_tilt_boundary_deg, landmark.centre[2], landmark.footprint[2])
    )


def table_row_means(robot: str) -> dict[tuple[int, int], float]:
    """The paper's mean final distance per navigation size (Table 13 or 14), over the six camera sizes (cm)."""
    cells = paper.MAC_TABLES[robot]["cm"]
    return {n: float(np.mean([float(cells[n, c]) for c in paper.CAMERA_SIZES])) for n in paper.NAVIGATION_SIZES}


@dataclass(frozen=True)
class Row:
    """One navigation size of the calibration table (cm).

    :param grid: the navigation grid.
    :param peoplebot_paper_cut: the PeopleBot's goal-entry distance under the calibrated cut.
    :param peoplebot_uniform_cut: the same under the uniform cut (exponent 1).
    :param table_13: Table 13's row mean (the calibration's target).
    :param aibo_paper_cut: the Aibo's goal-entry distance under the calibrated cut.
    :param aibo_uniform_cut: the same under the uniform cut.
    :param table_14: Table 14's row mean (the test, never fitted).
    """

    grid: tuple[int, int]
    peoplebot_paper_cut: float
    peoplebot_uniform_cut: float
    table_13: float
    aibo_paper_cut: float
    aibo_uniform_cut: float
    table_14: float


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found.

    :param exponent: the fitted exponent (a multiple of :data:`STEP`).
    :param rms_cm: the root mean square of the PeopleBot's residuals at it (cm).
    :param rows: one :class:`Row` per navigation size.
    """

    exponent: float
    rms_cm: float
    rows: tuple[Row, ...]

    def markdown(self) -> list[str]:
        """The table as markdown lines: Table 13 labelled calibration, Table 14 labelled test."""
        lines = [
            "| navigation | PeopleBot: paper cut | PeopleBot: uniform cut | Table 13 row mean (calibration) "
            "| Aibo: paper cut | Aibo: uniform cut | Table 14 row mean (test, never fitted) |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            lines.append(
                f"| {size_name(r.grid)} | {r.peoplebot_paper_cut:.1f} | {r.peoplebot_uniform_cut:.1f} | "
                f"{r.table_13:.2f} | {r.aibo_paper_cut:.1f} | {r.aibo_uniform_cut:.1f} | {r.table_14:.2f} |"
            )
        return lines


def calibrate(exponents: Sequence[float] = EXPONENTS) -> Calibration:
    """The least-squares exponent of the tilt cut on the PeopleBot's Table 13 (see the module docstring), and the
    table of goal-entry distances under it and under the uniform cut beside Tables 13 and 14.

    :param exponents: the exponents tried.
    """
    sizes = paper.NAVIGATION_SIZES
    target = table_row_means(CALIBRATION_ROBOT)
    errors = [sum((goal_entry_cm(CALIBRATION_ROBOT, n, p) - target[n]) ** 2 for n in sizes) for p in exponents]
    best = int(np.argmin(errors))
    exponent = float(exponents[best])
    test = table_row_means(TEST_ROBOT)
    rows = tuple(
        Row(
            n,
            goal_entry_cm(CALIBRATION_ROBOT, n, exponent),
            goal_entry_cm(CALIBRATION_ROBOT, n, 1.0),
            target[n],
            goal_entry_cm(TEST_ROBOT, n, exponent),
            goal_entry_cm(TEST_ROBOT, n, 1.0),
            test[n],
        )
        for n in sizes
    )
    return Calibration(exponent, float(np.sqrt(errors[best] / len(sizes))), rows)


# ------------------------------------------------------------------------------------------ sensitivity
#: The estimated profile values the sensitivity table moves, and by how much (m): ``(block, field)``.
SENSITIVITY_FIELDS = (("camera", "forward_offset_m"), ("body", "occluder_height_m"))
SENSITIVITY_DELTAS_M = (-0.05, -0.02, 0.02, 0.05)


def modified_platform(robot: str, block: str, name: str, delta_m: float):
    """The robot's platform spec with one value moved by ``delta_m`` (a copy: no profile file changes).

    :param robot: a shipped profile's name.
    :param block: ``"camera"`` or ``"body"``.
    :param name: the field.
    :param delta_m: the change (m).
    """
    import dataclasses

    from mac_envs.robots import load_profile

    platform = load_profile(robot).platform
    part = getattr(platform, block)
    changed = dataclasses.replace(part, **{name: max(getattr(part, name) + delta_m, 0.0)})
    return dataclasses.replace(platform, **{block: changed})


def sensitivity(
    robots: Sequence[str] = (CALIBRATION_ROBOT, TEST_ROBOT),
    exponent: float | None = None,
    deltas_m: Sequence[float] = SENSITIVITY_DELTAS_M,
) -> list[str]:
    """How the goal-entry distance (cm, under the tilt cut of ``exponent``) moves with the estimated profile
    values (:data:`SENSITIVITY_FIELDS`, each moved by ``deltas_m`` alone), per robot and navigation size, as
    markdown lines.

    :param robots: shipped profiles' names.
    :param exponent: the tilt cut; None: :data:`~sb3_mac.mac.mappings.PAPER_TILT_CUT_EXPONENT`.
    :param deltas_m: the changes (m).
    """
    from sb3_mac.mac.mappings import PAPER_TILT_CUT_EXPONENT

    exponent = PAPER_TILT_CUT_EXPONENT if exponent is None else exponent
    columns = [(block, name, d) for block, name in SENSITIVITY_FIELDS for d in deltas_m]
    lines = [
        "| robot | navigation | as profiled | "
        + " | ".join(f"{name} {d * 100:+.0f} cm" for _, name, d in columns)
        + " |",
        "|---|---|---:|" + "---:|" * len(columns),
    ]
    for robot in robots:
        for n in paper.NAVIGATION_SIZES:
            base = goal_entry_cm(robot, n, exponent)
            moved = [goal_entry_cm(robot, n, exponent, modified_platform(robot, b, name, d)) for b, name, d in columns]
            lines.append(
                f"| {robot} | {size_name(n)} | {base:.1f} | "
                + " | ".join(f"{m:.1f} ({m - base:+.1f})" for m in moved)
                + " |"
            )
    return lines


def profiled_values(robot: str) -> str:
    """The robot's values of :data:`SENSITIVITY_FIELDS` as text (e.g. ``"forward_offset_m 0.200 m, ..."``)."""
    from mac_envs.robots import load_profile

    platform = load_profile(robot).platform
    return ", ".join(f"{name} {getattr(getattr(platform, b), name):.3f} m" for b, name in SENSITIVITY_FIELDS)
