"""What a robot trial's row means: one definition of each outcome that the reports read.

Full MAC runs (and the hand-coded baseline's):

- :func:`excess`: the signed excess, final distance minus goal-entry distance (cm): negative is closer than the
  goal-entry distance (an overshoot), positive farther;
- :func:`reaches`: the run reached the goal: status ``"reached"`` (the landmark's direction in the navigation
  unit's goal node), or ``"contact"`` only where the goal-entry distance is itself contact (0 cm). A run that
  bumps into the landmark where the goal node begins farther out did *not* stop at its goal;
- :func:`on_target`: it reached the goal and ended with ``|excess| <=`` :data:`WITHIN_CM` (two-sided: ending far
  closer than the goal-entry distance fails as ending far beyond it does);
- :func:`ends_by_contact` and :func:`bad_contact` (contact where the goal-entry distance is not contact).

Camera-test trials: :func:`camera_dist`, the paper's Dist over every trial: the landmark's pixel distance from
the image centre, and for a trial whose landmark is never in view (so no pixel error exists), one stated value
for every robot, :data:`NOT_IN_VIEW_DIST`: half the image width, the offset at which a landmark leaves the image.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from sb3_mac.experiments.formatting import difference

#: "Within 2 cm": ``|excess| <= WITHIN_CM``.
WITHIN_CM = 2.0
#: A goal-entry distance at or below this (cm) is contact: the goal node begins only at the landmark.
CONTACT_CM = 1e-6
#: The camera test's Dist of a trial whose landmark is never in view, as words (see :func:`camera_dist`).
NOT_IN_VIEW_DIST = "half the image width"


def excess(row: Mapping[str, Any]) -> float | None:
    """A full run's signed excess (cm): its final distance minus its goal-entry distance; None without ground truth.

    :param row: a full-MAC-test or baseline trial's row.
    """
    return difference(row.get("final_distance_cm"), row.get("goal_entry_cm"))


def goal_entry_is_contact(row: Mapping[str, Any]) -> bool:
    """Whether the run's goal-entry distance is contact (0 cm)."""
    goal = row.get("goal_entry_cm")
    return goal is not None and goal <= CONTACT_CM


def ends_by_contact(row: Mapping[str, Any]) -> bool:
    """Whether the run ended with the base refusing to drive into the landmark."""
    return row.get("status") == "contact"


def bad_contact(row: Mapping[str, Any]) -> bool:
    """Whether the run ended by contact although its goal node begins before contact."""
    return ends_by_contact(row) and not goal_entry_is_contact(row)


def reaches(row: Mapping[str, Any]) -> bool:
    """Whether the run reached its goal (see the module docstring)."""
    return row.get("status") == "reached" or (ends_by_contact(row) and goal_entry_is_contact(row))


def on_target(row: Mapping[str, Any], within_cm: float = WITHIN_CM) -> bool:
    """Whether the run reached its goal and ended within ``within_cm`` of its goal-entry distance, either side.

    :param row: a full run's row.
    :param within_cm: the tolerance, cm (> 0).
    """
    if not within_cm > 0:
        raise ValueError(f"within_cm must be a positive distance in cm, got {within_cm!r}")
    value = excess(row)
    return reaches(row) and value is not None and abs(value) <= within_cm


def camera_dist(row: Mapping[str, Any], image_width: int) -> float:
    """A camera-test trial's Dist: its pixel error, or :data:`NOT_IN_VIEW_DIST` (``image_width / 2``) when the
    landmark was never in view (status ``"not_found"``). A trial that lost the landmark from view after a start
    in view also counts ``image_width / 2``.

    :param row: a camera-test trial's row.
    :param image_width: the robot's image width, px.
    """
    error = row.get("pixel_error")
    if error is None or (isinstance(error, float) and math.isnan(error)):
        return image_width / 2
    return float(error)


def counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """How full runs ended: ``runs``, ``reached`` (:func:`reaches`), ``on_target``, ``contact`` (every contact
    end), ``bad_contact`` and ``step_limit``."""
    return {
        "runs": len(rows),
        "reached": sum(reaches(r) for r in rows),
        "on_target": sum(on_target(r) for r in rows),
        "contact": sum(ends_by_contact(r) for r in rows),
        "bad_contact": sum(bad_contact(r) for r in rows),
        "step_limit": sum(r.get("status") == "step_limit" for r in rows),
    }
