"""The search unit (Fig. 5): move the camera, then the robot, until the landmark is in view.

Tilt level by tilt level (the current tilt first, then downwards, since the landmark is lower
than the camera, then upwards), a pan sweep over the whole pan range at every heading of the
base: a pan sweep at the current heading, then the base turns (half a turn on a robot whose
pan range and field of view cover half the circle, as every shipped robot's do; a third or
less of a turn on one with a narrower view, :func:`headings`) and the camera sweeps again, so
the whole circle is seen at one tilt before the next tilt is tried. A landmark behind the
robot is thus found after one sweep and one half-turn when it shows at the current tilt, not
after every tilt level in front. The first sweep runs from the current pan to both ends of the
range; each later one is one pass to the far end. Every turn is followed by a sweep: a failed
search ends with a sweep, never with a turn. It stops when the landmark is seen or
``max_ticks`` actions have been spent, and always ends.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from sb3_mac.mac.recognition import Detection, LandmarkRecognizer
from sb3_mac.mac.robot import PAN_LEFT, PAN_RIGHT, ROTATE_LEFT, TILT_DOWN, TILT_UP


@dataclass(frozen=True)
class SearchResult:
    """:param found: whether the landmark came into view. :param ticks: actions spent.
    :param detection: the last detection."""

    found: bool
    ticks: int
    detection: Detection


def _tilt_levels(profile, tilt_deg: float) -> list[float]:
    low, high = profile.camera.tilt_range_deg
    spacing = 0.8 * profile.camera.vfov_deg
    down = [tilt_deg - k * spacing for k in range(1, 1 + math.ceil((tilt_deg - low) / spacing))]
    up = [tilt_deg + k * spacing for k in range(1, 1 + math.ceil((high - tilt_deg) / spacing))]
    return [tilt_deg, *(max(t, low) for t in down), *(min(t, high) for t in up)]


def headings(profile) -> int:
    """The base headings a search sweeps at each tilt level so that the camera sees the whole circle: a sweep
    sees the pan range plus half the field of view for sure (the landmark in the image's middle half), so
    ``ceil(360 / (pan range + hfov / 2))``; 2 (a half-turn) on every shipped robot."""
    camera = profile.camera
    low, high = camera.pan_range_deg
    return max(1, math.ceil(360.0 / (high - low + camera.hfov_deg / 2) - 1e-9))


def _plan(robot) -> Iterator[tuple[str, int, Callable[[], bool] | None]]:
    """The search's moves as ``(kind, action, done)``: repeat ``action`` until ``done()`` or refused.

    A generator, resumed only once the previous move is done, so each pass reads where the head is then."""
    profile = robot.platform
    pan_low, pan_high = profile.camera.pan_range_deg
    half_pan = profile.camera.pan_step_deg / 2
    half_tilt = profile.camera.tilt_step_deg / 2
    n_headings = headings(profile)
    turn_steps = math.ceil(360.0 / n_headings / profile.base.rotate_step_deg)

    def to_left() -> bool:
        return robot.read_pan_tilt()[0] >= pan_high - half_pan

    def to_right() -> bool:
        return robot.read_pan_tilt()[0] <= pan_low + half_pan

    first = True
    for level in _tilt_levels(profile, robot.read_pan_tilt()[1]):
        for heading in range(n_headings):
            if heading > 0:  # the next heading: turn, then sweep there
                for _ in range(turn_steps):
                    yield "base", ROTATE_LEFT, None
            yield "camera", TILT_DOWN, (lambda lv=level: robot.read_pan_tilt()[1] <= lv + half_tilt)
            yield "camera", TILT_UP, (lambda lv=level: robot.read_pan_tilt()[1] >= lv - half_tilt)
            if first:  # from wherever the head is: to both ends
                first = False
                yield "camera", PAN_LEFT, to_left
                yield "camera", PAN_RIGHT, to_right
            elif (pan := robot.read_pan_tilt()[0]) - pan_low <= pan_high - pan:
                yield "camera", PAN_LEFT, to_left  # one pass, to the far end
            else:
                yield "camera", PAN_RIGHT, to_right


#: The most ticks one search may spend, in every controller (the whole plan of a shipped robot fits).
SEARCH_TICKS = 5000


def search_budget(ticks_left: int, budget: int = SEARCH_TICKS) -> int:
    """The ticks the next search may spend: its own budget, or what is left of the run's tick limit."""
    return max(0, min(budget, ticks_left))


def failed_search_status(result: SearchResult, seen: bool, ticks_left: int, budget: int = SEARCH_TICKS) -> str:
    """Why a run ends after a search that did not find the landmark, the same rule in every controller.

    :param result: the failed search.
    :param seen: whether the landmark was seen earlier in the run.
    :param ticks_left: the run's ticks left when the search began.
    :param budget: the search's own budget.
    :return: ``"step_limit"`` if the run's tick limit cut the search short of its own budget; else ``"lost"``
        (the landmark was seen before) or ``"not_found"``.
    """
    if result.found:
        raise ValueError("failed_search_status needs a search that did not find the landmark")
    if result.ticks >= ticks_left and result.ticks < budget:
        return "step_limit"
    return "lost" if seen else "not_found"


def search(
    robot,
    recognizer: LandmarkRecognizer,
    max_ticks: int,
    on_tick: Callable[[str, int, bool, Detection], None] | None = None,
) -> SearchResult:
    """Search for the landmark (see the module docstring).

    :param robot: a :class:`~sb3_mac.mac.robot.Robot`.
    :param recognizer: the landmark recognition unit.
    :param max_ticks: the most actions to spend.
    :param on_tick: called after every action with ``(kind, action, executed, detection)``.
    :return: a :class:`SearchResult`.
    """
    detection = recognizer.detect(robot.read_image())
    ticks = 0
    if detection.visible:
        return SearchResult(True, 0, detection)
    for kind, action, done in _plan(robot):
        while done is None or not done():
            if ticks >= max_ticks:
                return SearchResult(False, ticks, detection)
            command = robot.command_pan_tilt if kind == "camera" else robot.command_base
            executed = bool(command(action))
            ticks += 1
            detection = recognizer.detect(robot.read_image())
            if on_tick is not None:
                on_tick(kind, action, executed, detection)
            if detection.visible:
                return SearchResult(True, ticks, detection)
            if not executed or done is None:
                break
    return SearchResult(False, ticks, detection)
