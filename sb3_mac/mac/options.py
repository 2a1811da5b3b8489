"""The MAC controller's test-time choices, as one record: the paper's protocol, and each addition of ours as a
named option that can be switched on alone (:class:`ControllerOptions`).

The paper describes one controller: the camera unit's node is the landmark's pixel cut uniformly into the
network's nodes ("each node covers a region of the image 40x40 pixels"), the navigation unit's node is the
camera's pan and tilt, both units pick their moves by Eq. 6 (the only action selection it describes), and an
action is executed as it is chosen. :data:`PAPER` is that controller. Our additions (:data:`ADDITIONS`), each
off there:

- ``goal_band``: the camera unit's goal node is a band :data:`~sb3_mac.mac.mappings.GOAL_BAND_STEPS` camera
  steps' image shift wide, at every grid size, instead of the uniform cut's cell;
- ``head_lag_correction``: where the landmark is more than that many steps' image shift off-centre, its
  direction is the head's angle corrected by its pixel offset (a head slewing a step per tick lags a turning
  base), instead of the head's angles alone;
- ``pixel_direction``: the landmark's tilt is always the head's tilt corrected by the landmark's pixel offset (the
  pinhole back-projection, also inside the goal band), instead of the head's tilt (the paper's) or the correction
  only beyond the band (``head_lag_correction``). The head's angles move in whole steps and rest up to half a goal
  band off the landmark; where the goal row is narrower than a tilt step (the PeopleBot's at 17x13) the head's tilt
  can step from the row above it past it, and the robot drives on into the landmark, and ``goal_step_rounding``'s
  estimate of how far it is short of the goal row errs by up to half a band. Only the tilt: near the landmark a
  rotation of the base turns its direction by more than a fine grid's column, and a continuous pan turns the
  robot back and forth across the goal column (measured on development starts at 33x25). Chosen on development
  starts;
- ``hysteresis``: the navigation node changes only once the direction is
  :data:`~sb3_mac.mac.controller.NAVIGATION_HYSTERESIS` node widths past its edge, except into the goal node and
  in the goal's row (a landmark that drifts out of the goal column as the robot closes in is turned to, instead
  of the centre column being kept and the robot driven on into the landmark; chosen on development starts);
- ``veto``: an action the recognition predicts would lose the landmark is not executed;
- ``camera_greedy`` / ``navigation_greedy``: a unit's moves are its greedy ones
  (``predict(deterministic=True)``) instead of drawn by Eq. 6;
- ``base_waits_for_camera``: the navigation unit's move waits until the camera has caught up with the
  landmark (the landmark in the camera's goal node, or the camera's last action refused at a limit or
  vetoed). Near the landmark one base step turns its direction faster than a head slewing a step per tick
  follows (an Aibo step turns it by about 8 deg at its goal-entry distance, its head 0.9 deg per tick): the
  landmark's blob is cut by the image's edge, its detected centre is too high, the goal row is missed and the
  robot drives on to contact. Waiting starts every step from a centred landmark;
- ``goal_step_rounding``: the run also ends ``"reached"`` one step early, when the camera has caught up, the
  navigation node is the goal column one row above the goal row, and one forward step is predicted (the veto's
  floor model: the camera's height and the base's step from the platform spec) to carry the landmark's direction
  farther past the goal row's edge than it is now short of it: the run ends at the step nearest the goal-entry
  distance rather than the first step past it (a base step longer than the tolerance, the Aibo's 3 cm, would
  otherwise end up to a whole step inside it). Ties go to stopping: the step is taken only where it is nearer by
  more than one pixel of tilt's worth of distance, as a step too far can end in contact where the goal row is
  shallow (a development start of the PeopleBot at 17x13: 0.98 cm short, read as 1.06 cm, stepped into the ball);
- ``circle_fit``: a landmark blob that touches the frame's edge is centred by the circle fitted to its outline
  inside the frame (:func:`~sb3_mac.mac.recognition.fit_circle`) instead of by its centroid, which the crop pulls
  toward the image's middle. At its goal the ball fills the frame of a low camera with a narrow field of view
  (the MuJoCo minibot's 30 deg at 20 cm), so every offset crops it: the centroid then reads the ball above its
  centre with the head above it, and a camera that centres it stops short (docs/simulator_gaps.md, "Near the
  goal"). Ours with and without it on development starts: docs/development_reading.md
  (``python scripts/development_reading.py``).

:data:`OURS` has every addition on except ``navigation_greedy`` (:data:`OURS_ADDITIONS`): greedy navigation moves
repeat Table 2's tie of "backward" with the rotation for as long as a node lasts, and a robot backs away for
metres; they are measured in the ablation and left off. ``base_waits_for_camera``, ``goal_step_rounding``,
``circle_fit`` and ``pixel_direction`` were chosen on development starts only (the paper's orientations and
draws of our own, :func:`~sb3_mac.experiments.start_sets.development_starts`), never on the held-out set.
The navigation mapping's tilt cut (``tilt_cut``) is not an addition: it is
the paper's, calibrated (:data:`~sb3_mac.mac.mappings.PAPER_TILT_CUT_EXPONENT`), in both; ``"uniform"`` is the
equal-rows cut this project used before, kept for comparison.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

#: The additions of ours, each a boolean field of :class:`ControllerOptions` that is False in :data:`PAPER`.
ADDITIONS = (
    "goal_band",
    "head_lag_correction",
    "pixel_direction",
    "hysteresis",
    "veto",
    "camera_greedy",
    "navigation_greedy",
    "base_waits_for_camera",
    "goal_step_rounding",
    "circle_fit",
)
#: The additions our controller (:data:`OURS`) has on: all but greedy navigation moves.
OURS_ADDITIONS = tuple(name for name in ADDITIONS if name != "navigation_greedy")
#: The navigation mapping's tilt cuts (see :class:`~sb3_mac.mac.mappings.NavigationMapping`).
TILT_CUTS = ("paper", "uniform")


@dataclass(frozen=True)
class ControllerOptions:
    """The controller's test-time choices (see the module docstring); the defaults are the paper's protocol.

    :param goal_band: the camera goal node a band of fixed width in camera steps (ours) instead of the uniform
        cut's cell (the paper's).
    :param head_lag_correction: correct the landmark's direction by its pixel offset where the head lags.
    :param pixel_direction: the landmark's tilt always from its pixel (the head's tilt corrected by its offset),
        not only where the head lags.
    :param hysteresis: keep the navigation node for a margin past its edges.
    :param veto: do not execute an action predicted to lose the landmark.
    :param camera_greedy: the camera unit's greedy moves instead of Eq. 6's draws.
    :param navigation_greedy: the navigation unit's greedy moves instead of Eq. 6's draws.
    :param base_waits_for_camera: the navigation unit's move waits until the camera has caught up.
    :param goal_step_rounding: end one forward step early where that step would overshoot the goal row's edge
        by more than the landmark is short of it.
    :param circle_fit: centre a landmark cut off by the frame's edge by a fitted circle instead of its centroid.
    :param tilt_cut: the navigation mapping's cut of the tilt range into rows, one of :data:`TILT_CUTS`.
    """

    goal_band: bool = False
    head_lag_correction: bool = False
    pixel_direction: bool = False
    hysteresis: bool = False
    veto: bool = False
    camera_greedy: bool = False
    navigation_greedy: bool = False
    base_waits_for_camera: bool = False
    goal_step_rounding: bool = False
    circle_fit: bool = False
    tilt_cut: str = "paper"

    def __post_init__(self) -> None:
        for name in ADDITIONS:
            value = getattr(self, name)
            if not isinstance(value, bool):
                raise ValueError(f"ControllerOptions.{name} must be True or False, got {value!r}")
        if self.tilt_cut not in TILT_CUTS:
            raise ValueError(f"ControllerOptions.tilt_cut must be one of {', '.join(TILT_CUTS)}, got {self.tilt_cut!r}")

    @property
    def additions(self) -> tuple[str, ...]:
        """The additions switched on, in :data:`ADDITIONS` order."""
        return tuple(name for name in ADDITIONS if getattr(self, name))

    @property
    def name(self) -> str:
        """A short name: ``"paper"``, ``"ours"`` (:data:`OURS_ADDITIONS`), ``"ours+navigation_greedy"``, or
        ``"paper+<addition>+..."``; a tilt cut other than the paper's is appended as ``"/<cut> tilt cut"``."""
        on = self.additions
        if on == OURS_ADDITIONS:
            base = "ours"
        elif on == ADDITIONS:
            base = "ours+navigation_greedy"
        else:
            base = "+".join(("paper", *on))
        return base if self.tilt_cut == "paper" else f"{base}/{self.tilt_cut} tilt cut"

    def describe(self) -> dict[str, Any]:
        """Every field as plain data (part of a robot trial's key)."""
        return dataclasses.asdict(self)

    def with_(self, **changes: Any) -> ControllerOptions:
        """A copy with ``changes`` (field names of this class)."""
        return dataclasses.replace(self, **changes)


#: The paper's protocol: uniform camera cut, the head's angles, no hysteresis, no veto, both units' moves by Eq. 6,
#: the calibrated tilt cut.
PAPER = ControllerOptions()
#: Our controller: the additions of :data:`OURS_ADDITIONS` on.
OURS = ControllerOptions(**{name: True for name in OURS_ADDITIONS})


def ablation() -> list[ControllerOptions]:
    """The ablation's controllers: the paper's protocol, each addition switched on alone, then ours."""
    return [PAPER, *(PAPER.with_(**{name: True}) for name in ADDITIONS), OURS]


def options_named(name: str) -> ControllerOptions:
    """The options of a :attr:`ControllerOptions.name`: ``"paper"``, ``"ours"``, ``"ours+navigation_greedy"``, or
    ``"paper+<addition>+..."`` (additions from :data:`ADDITIONS`), optionally followed by ``"/uniform tilt cut"``.

    :param name: the name.
    :raises ValueError: naming the part that is not understood and what is expected.
    """
    text, _, cut = str(name).partition("/")
    tilt_cut = "paper"
    if cut:
        tilt_cut = cut.removesuffix(" tilt cut")
        if tilt_cut not in TILT_CUTS:
            raise ValueError(f"controller {name!r}: expected '/<cut> tilt cut' with a cut of {TILT_CUTS}")
    if text in ("ours", "ours+navigation_greedy"):
        return OURS.with_(tilt_cut=tilt_cut, navigation_greedy=text != "ours")
    base, *added = text.split("+")
    unknown = [a for a in added if a not in ADDITIONS]
    if base != "paper" or unknown:
        raise ValueError(
            f"controller {name!r}: expected 'paper', 'ours' or 'paper+<addition>+...' with additions from "
            f"{', '.join(ADDITIONS)}"
        )
    return PAPER.with_(tilt_cut=tilt_cut, **{a: True for a in added})
