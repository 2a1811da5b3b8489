"""One robot trial of the paper's robot tests, as data: what it runs (:class:`TrialSpec`), what it measured
(:class:`TrialResult`), how it runs (:func:`run_trial`, against the :class:`~sb3_mac.mac.robot.Robot`
protocol) and where finished trials are kept (:class:`TrialRecord`, one append-only JSON-lines file); many trials
at once: :mod:`~sb3_mac.experiments.robot_trial_runs`; the fine-tuning: :mod:`~sb3_mac.experiments.robot_fine_tune`.

A trial is one of four kinds (:data:`KINDS`):

- ``"camera"``: the camera test (Tables 5-11), :meth:`~sb3_mac.mac.MACController.align_camera` within the
  paper's 60 s (``max_steps`` is the profile's camera budget, :func:`camera_budget`);
- ``"mac"``: the full MAC test (Tables 12-14), :meth:`~sb3_mac.mac.MACController.run`;
- ``"baseline"``: the same approach driven by the hand-coded controller (:mod:`sb3_mac.mac.baseline`);
- ``"finetune"``: the navigation unit fine-tuned on RobotNavigation-v0, before/after/from scratch.

The robot comes from a :data:`~sb3_mac.mac.robot.RobotFactory` (a robot for a
:class:`~sb3_mac.mac.robot.Start`); the default (:class:`ProfileRobotFactory`) builds the profile's robot in its
simulator (:func:`sb3_mac.experiments.simulators.make_robot`: a :class:`mac_envs.robots.SimulatedRobot`, or a
:class:`mac_envs.mujoco_robots.MujocoRobot` for a MuJoCo profile), and a real driver's factory runs the same tests.
Every robot a trial makes is closed when the trial is done (:func:`~sb3_mac.experiments.simulators.close_robot`: a
MuJoCo robot's renderer). What only a simulator
knows (the final distance, the goal-entry distance, contact) is read through :func:`sb3_mac.mac.robot.ground_truth`:
a robot without it yields None there, which reports print ``n/a``.

:attr:`TrialSpec.key` hashes every input: the kind, the profile's name and the SHA-256 of its file, the
start, both units (algorithm, role, grid and file hash; not the path), the controller, its coupling and its
options (:class:`~sb3_mac.mac.options.ControllerOptions`: which of our additions are on), the tick limit, the
fine-tuning settings and :data:`TRIALS_VERSION`.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mac_envs.contract import ROLES, camera_budget_ticks
from sb3_mac.experiments.keyed_lines import KeyedLines
from sb3_mac.mac.options import PAPER, ControllerOptions
from sb3_mac.mac.robot import Robot, RobotFactory, Start, ground_truth
from sb3_mac.mac.units import seed_draws

#: Part of every trial's key. v7: the key became a hash of the whole :class:`TrialSpec` (the tick limit, the
#: profile's file content and the camera unit of a fine-tuning were missing before); a ``trials.jsonl`` written
#: by older code is not reused (its lines are skipped), every trial runs again once. v8: a unit is keyed by its
#: :func:`~sb3_mac.mac.units.unit_hash` (role, grid, weights) instead of its file's bytes, and a trial seeds its
#: units' action spaces too (DQN's random actions), so its draws no longer depend on the trials run before it.
#: v9: the result field ``floor_cm`` is ``goal_entry_cm`` (the goal-entry distance; numbers unchanged), so a
#: line of v8 is not read with that field missing: its trials run again once.
#: v10: a trial names its controller's options (the paper's protocol by default) instead of the navigation unit's
#: move selection; a run ending by contact has status ``"contact"``; the camera test's start offset is drawn per
#: (bearing, seed).
TRIALS_VERSION = "v10-options"
#: The kinds of trial (see the module docstring).
KINDS = ("camera", "mac", "baseline", "finetune")
#: The modules that run a kind of trial outside this one, by name (imported when such a trial runs): a kind's
#: trials hold that module's import closure in their code key (:func:`trial_code_key`); the others do not. Only
#: the fine-tuning trains, so only its trials depend on the experiment runner.
KIND_MODULES: dict[str, str] = {"finetune": "sb3_mac.experiments.robot_fine_tune"}
#: How the two units are coupled in the MAC controller (see ``MACController(coupling=...)``).
COUPLINGS = ("concurrent", "threshold")


def camera_budget(profile: Any) -> int:
    """Ticks equivalent to the paper's 60 s: as many camera steps as the head slews in 60 s.

    :param profile: a robot profile (its ``camera`` block).
    """
    camera = profile.camera
    return camera_budget_ticks(camera.slew_deg_per_s, camera.pan_step_deg, camera.tilt_step_deg)


def _grid(value: Any, what: str) -> tuple[int, int]:
    try:
        grid = tuple(int(v) for v in value)
    except (TypeError, ValueError):
        grid = ()
    if len(grid) != 2 or min(grid) < 1 or any(int(v) != v for v in value):
        raise ValueError(f"{what} must be two positive integers (nx, ny), got {value!r}")
    return grid  # type: ignore[return-value]


def _positive_int(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{what} must be a positive integer, got {value!r}")
    return int(value)


def _choice(value: Any, choices: Sequence[str], what: str) -> str:
    if value not in choices:
        raise ValueError(f"{what} must be one of {', '.join(choices)}, got {value!r}")
    return value


@dataclass(frozen=True)
class Unit:
    """A trained unit driving the trials.

    :param algo: the algorithm (a zoo name, e.g. ``"foster_ac"``).
    :param role: ``"camera"`` or ``"navigation"``.
    :param grid: its grid ``(nx, ny)``.
    :param path: its model file (where it is loaded from; not part of a trial's key or of equality).
    :param digest: the unit's hash (:func:`sb3_mac.mac.units.unit_hash`: its role, grid and weights, so the
        same training seed gives the same hash), part of a trial's key.
    """

    algo: str
    role: str
    grid: tuple[int, int]
    path: str = field(compare=False)
    digest: str

    def __post_init__(self) -> None:
        if not isinstance(self.algo, str) or not self.algo:
            raise ValueError(f"Unit.algo must be an algorithm name, got {self.algo!r}")
        _choice(self.role, ROLES, "Unit.role")
        object.__setattr__(self, "grid", _grid(self.grid, "Unit.grid"))
        if not isinstance(self.digest, str) or not self.digest:
            raise ValueError(f"Unit.digest must be the unit's hash (sb3_mac.mac.units.unit_hash), got {self.digest!r}")

    def describe(self) -> dict[str, Any]:
        """What a trial's key holds of the unit (no path)."""
        return {"algo": self.algo, "role": self.role, "grid": list(self.grid), "digest": self.digest}


@dataclass(frozen=True)
class FineTune:
    """The settings of a fine-tuning trial.

    :param steps: RobotNavigation-v0 steps of fine-tuning (and of the unit trained from scratch), >= 1.
    :param orientations: the full MAC test's start bearings the tuned unit then drives from (the plan's; the
        paper's are :data:`sb3_mac.experiments.paper.MAC_TEST_ORIENTATIONS`).
    :param starts: the env's start states ``(bearing_deg, distance_m)`` the Error is measured over; None:
        the env's own.
    :param max_moves: RobotNavigation-v0's base moves per step.
    :param max_episode_steps: its episode limit; None: the env's default.
    """

    steps: int
    orientations: tuple[int, ...]
    starts: tuple[tuple[float, float], ...] | None = None
    max_moves: int = 20
    max_episode_steps: int | None = None

    def __post_init__(self) -> None:
        _positive_int(self.steps, "FineTune.steps")
        _positive_int(self.max_moves, "FineTune.max_moves")
        if self.max_episode_steps is not None:
            _positive_int(self.max_episode_steps, "FineTune.max_episode_steps")
        if self.starts is not None:
            object.__setattr__(self, "starts", tuple((float(b), float(d)) for b, d in self.starts))
        object.__setattr__(self, "orientations", tuple(self.orientations))
        if not self.orientations:
            raise ValueError("FineTune.orientations must name at least one start bearing, got none")

    def describe(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["starts"] = None if self.starts is None else [list(s) for s in self.starts]
        data["orientations"] = [float(o) for o in self.orientations]
        return data


def profile_file(profile: str | os.PathLike) -> Path:
    """The file of a profile of either simulator given by name (a shipped one) or path, as
    :func:`sb3_mac.experiments.simulators.load_robot_profile` reads it. An unknown name or a missing file raises
    ``ValueError``.

    :param profile: a shipped profile's name (ours or MuJoCo's) or a ``.yml`` path.
    """
    source = _source(str(profile))
    if not source or not Path(source).is_file():
        raise ValueError(f"robot profile {profile!r}: expected a profile loaded from a file, got source {source!r}")
    return Path(source)


@functools.lru_cache(maxsize=256)
def _source(profile: str) -> str:
    from sb3_mac.experiments.simulators import load_robot_profile

    return load_robot_profile(profile).source


@functools.lru_cache(maxsize=256)
def _profile_identity(profile: str, mtime_ns: int, size: int) -> tuple[str, str]:
    from sb3_mac.experiments.simulators import load_robot_profile

    path = profile_file(profile)
    return load_robot_profile(profile).name, hashlib.sha256(path.read_bytes()).hexdigest()


def profile_identity(profile: str | os.PathLike) -> tuple[str, str]:
    """A profile's name and the SHA-256 of its file's content (what a trial's key holds of the robot).

    :param profile: a shipped profile's name (ours or MuJoCo's) or a ``.yml`` path.
    """
    path = profile_file(profile)
    stat = path.stat()
    return _profile_identity(str(profile), stat.st_mtime_ns, stat.st_size)


@dataclass(frozen=True)
class TrialSpec:
    """One trial: frozen and hashable; :attr:`key` hashes every input (see the module docstring).

    :param kind: one of :data:`KINDS`.
    :param profile: the robot profile, a shipped name or a ``.yml`` path (as ``--robots`` gives it).
    :param start: the landmark's bearing (and distance) and the seed.
    :param camera: the camera unit.
    :param navigation: the navigation unit (for ``"baseline"`` it names the grid whose goal-entry distance the
        run has).
    :param max_steps: the tick limit; for the camera test the profile's camera budget (:func:`camera_budget`).
    :param coupling: one of :data:`COUPLINGS`.
    :param options: the MAC controller's options (default the paper's protocol; not read by the baseline).
    :param keep_poses: also keep the run's poses (for the pictures).
    :param fine_tune: the settings of a ``"finetune"`` trial (required there, else None).
    """

    kind: str
    profile: str
    start: Start
    camera: Unit
    navigation: Unit
    max_steps: int
    coupling: str = "concurrent"
    options: ControllerOptions = PAPER
    keep_poses: bool = False
    fine_tune: FineTune | None = None

    def __post_init__(self) -> None:
        _choice(self.kind, KINDS, "TrialSpec.kind")
        _choice(self.coupling, COUPLINGS, "TrialSpec.coupling")
        if not isinstance(self.options, ControllerOptions):
            raise ValueError(f"TrialSpec.options must be a sb3_mac.mac.options.ControllerOptions, got {self.options!r}")
        _positive_int(self.max_steps, "TrialSpec.max_steps")
        if not isinstance(self.start, Start):
            raise ValueError(f"TrialSpec.start must be a sb3_mac.mac.robot.Start, got {self.start!r}")
        for role in ROLES:
            unit = getattr(self, role)
            if not isinstance(unit, Unit) or unit.role != role:
                raise ValueError(f"TrialSpec.{role} must be a Unit of role {role!r}, got {unit!r}")
        if (self.kind == "finetune") != isinstance(self.fine_tune, FineTune):
            raise ValueError(
                f"TrialSpec.fine_tune must be a FineTune exactly for kind 'finetune', got {self.fine_tune!r} "
                f"for kind {self.kind!r}"
            )
        if self.kind == "camera" and self.start.distance_m is not None:
            raise ValueError(
                f"the camera test starts at its own distance; expected Start.distance_m None, got {self.start}"
            )
        object.__setattr__(self, "profile", str(self.profile))
        profile_identity(self.profile)  # an unknown profile fails here

    @property
    def controller(self) -> str:
        """``"baseline"`` for the hand-coded controller, else ``"mac"``."""
        return "baseline" if self.kind == "baseline" else "mac"

    @property
    def test(self) -> str:
        """The robot test the trial belongs to: ``"camera"``, ``"mac"`` (baseline runs too) or ``"finetune"``."""
        return "mac" if self.kind == "baseline" else self.kind

    def describe(self) -> dict[str, Any]:
        """Every input of the trial as plain data (no paths): what :attr:`key` hashes, the code that runs it
        included (:func:`trial_code_key`)."""
        name, digest = profile_identity(self.profile)
        return {
            "version": TRIALS_VERSION,
            "kind": self.kind,
            "profile": {"name": name, "sha256": digest},
            "start": {
                "bearing_deg": float(self.start.bearing_deg),
                "distance_m": None if self.start.distance_m is None else float(self.start.distance_m),
                "seed": int(self.start.seed),
            },
            "camera": self.camera.describe(),
            "navigation": self.navigation.describe(),
            "controller": self.controller,
            "coupling": self.coupling,
            "options": self.options.describe(),
            "max_steps": self.max_steps,
            "keep_poses": bool(self.keep_poses),
            "fine_tune": None if self.fine_tune is None else self.fine_tune.describe(),
            "code": trial_code_key(tuple(sorted({self.camera.algo, self.navigation.algo})), self.kind),
        }

    @functools.cached_property
    def key(self) -> str:
        """The SHA-256 (32 hex digits) of :meth:`describe`."""
        text = json.dumps(self.describe(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:32]


@functools.cache
def trial_code_key(algos: tuple[str, ...] = (), kind: str = "mac") -> str:
    """The code key of a robot trial of ``kind`` whose units are of the zoo algorithms ``algos``: the import
    closure of this module (the controller, the baseline, both simulators, the units' loading and checks), of the
    module that runs the kind (:data:`KIND_MODULES`: the fine-tuning's, which reaches the runner) and of the units'
    learners' modules (:func:`~sb3_mac.experiments.code_key.learner_module`: FosterAC's; SB3's PPO and DQN have
    none of ours), and the library versions (:func:`~sb3_mac.experiments.code_key.code_key`), so a trial made by
    other code is run again. The zoo imports our learners by name, so no other learner is in it; nor is how units
    are trained (a unit is keyed by its weights, :attr:`Unit.digest`) or how trials are scheduled
    (:mod:`~sb3_mac.experiments.robot_trial_runs`).

    :param algos: the algorithms of the trial's camera and navigation units.
    :param kind: one of :data:`KINDS`.
    """
    from sb3_mac.experiments.code_key import code_key, learner_module

    modules = [module for module in map(learner_module, algos) if module]
    kind_module = KIND_MODULES.get(_choice(kind, KINDS, "kind"))
    return code_key([__name__, *([kind_module] if kind_module else []), *modules])


@dataclass(frozen=True)
class TrialResult:
    """What one trial measured. Fields a kind does not measure are None; so are the ground-truth fields
    (``final_distance_cm``, ``goal_entry_cm``, ``contact``) on a robot without ground truth.

    :param key: the trial's :attr:`TrialSpec.key`.
    :param status: the run's end (``MACRecord.status`` / ``AlignRecord.status``); None for fine-tuning, or
        ``"not_found"`` for a fine-tuning not run because the landmark cannot be seen (:func:`landmark_in_view`).
    :param ticks: ticks used.
    :param vetoes: actions not executed by the lost-landmark veto.
    :param success: camera test: whether the landmark ended in the goal node.
    :param pixel_error: camera test: the landmark centre's distance to the image centre (px; None out of view,
        reported ``n/a``).
    :param final_distance_cm: full test: the robot's front to the landmark at the end (cm).
    :param goal_entry_cm: full test: the robot's goal-entry distance for the navigation grid (cm): the
        distance at which the centred landmark first maps into the navigation unit's goal node.
    :param contact: full test: whether the run ended with the base refusing to drive into the landmark.
    :param lost_events: full test: times the landmark left the image while tracking.
    :param search_ticks: full test: ticks spent searching.
    :param poses: the run's poses ``(x, y, heading)`` when the spec asked to keep them.
    :param landmark_xy: the landmark's position when the poses are kept.
    :param fine_tune: fine-tuning: ``before``/``after``/``scratch`` errors and the ``mac`` runs.
    :param seconds: wall clock of the trial (not a result: it differs from run to run).
    :param commit: the git commit of the code that ran it (:func:`~sb3_mac.experiments.code_key.source_commit`),
        set by the driver that recorded it; not a result and not part of the key (the code key is).
    """

    key: str
    status: str | None = None
    ticks: int | None = None
    vetoes: int | None = None
    success: bool | None = None
    pixel_error: float | None = None
    final_distance_cm: float | None = None
    goal_entry_cm: float | None = None
    contact: bool | None = None
    lost_events: int | None = None
    search_ticks: int | None = None
    poses: list | None = None
    landmark_xy: list | None = None
    fine_tune: dict | None = None
    seconds: float = 0.0
    commit: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The result as plain data (one line of a :class:`TrialRecord`)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrialResult:
        """The result of :meth:`as_dict`; unknown fields raise ``ValueError``.

        :param data: a dict from :meth:`as_dict`.
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown or "key" not in data:
            raise ValueError(f"expected a TrialResult's fields {sorted(names)}, got {sorted(data)}")
        return cls(**data)

    def row(self, spec: TrialSpec) -> dict[str, Any]:
        """The flat view the reports read: the spec's inputs (``kind`` is the spec's :attr:`~TrialSpec.test`,
        ``controller`` tells the baseline apart) beside what was measured.

        :param spec: the trial's spec (its key must be this result's).
        """
        if spec.key != self.key:
            raise ValueError(f"result {self.key} is not the result of trial {spec.key}")
        row: dict[str, Any] = {
            "kind": spec.test,
            "robot": spec.profile,
            "angle": None if spec.kind == "finetune" else spec.start.bearing_deg,  # it drives from several
            "seed": spec.start.seed,
            "controller": spec.controller,
            "coupling": spec.coupling,
            "options": spec.options.name,
            "distance_m": spec.start.distance_m,
            "max_steps": spec.max_steps,
            "camera_algo": spec.camera.algo,
            "camera_grid": spec.camera.grid,
            "camera_hash": spec.camera.digest,
            "navigation_algo": spec.navigation.algo,
            "navigation_grid": spec.navigation.grid,
            "navigation_hash": spec.navigation.digest,
            "key": self.key,
        }
        if spec.fine_tune is not None:
            row["steps"] = spec.fine_tune.steps
            row.update(self.fine_tune or {})
        measured = {k: v for k, v in self.as_dict().items() if k not in ("key", "fine_tune", "seconds")}
        measured["commit"] = self.commit  # which code ran it (kept even when unknown)
        # None there: measured, but not available
        kept = {"mac": _GROUND_TRUTH_FIELDS, "camera": ("pixel_error",)}.get(spec.test, ())
        row.update({k: v for k, v in measured.items() if v is not None or k in kept})
        return row


#: The fields that hold None on a robot without ground truth (kept in a row as None: reports print n/a).
_GROUND_TRUTH_FIELDS = ("final_distance_cm", "goal_entry_cm", "contact")


# ------------------------------------------------------------------------------------------ robots
@dataclass(frozen=True)
class ProfileRobotFactory:
    """The default :data:`~sb3_mac.mac.robot.RobotFactory`: a new robot of the profile for each start, in the
    profile's simulator (:func:`sb3_mac.experiments.simulators.make_robot`: ours, or MuJoCo for a MuJoCo profile);
    for the camera test, :func:`sb3_mac.experiments.simulators.camera_test_robot` (the landmark in view).

    :param profile: the robot profile, a shipped name (ours or MuJoCo's) or a path.
    :param camera_test: build the camera test's robot.
    """

    profile: str
    camera_test: bool = False

    def __call__(self, start: Start) -> Robot:
        from sb3_mac.experiments.simulators import camera_test_robot, load_robot_profile, make_robot

        profile = load_robot_profile(self.profile)
        if self.camera_test:
            return camera_test_robot(profile, start.bearing_deg, start.seed)
        return make_robot(profile, start.bearing_deg, start.distance_m, start.seed)


#: The factory's name from when it built our simulator's robots only.
SimulatedRobotFactory = ProfileRobotFactory


def default_factory(spec: TrialSpec) -> RobotFactory:
    """The robot of ``spec``'s profile in its simulator, set up for its kind of test.

    :param spec: the trial.
    """
    return ProfileRobotFactory(spec.profile, camera_test=spec.kind == "camera")


# ------------------------------------------------------------------------------------------ units
_MODELS: dict[str, Any] = {}


def load_unit(unit: Unit) -> Any:
    """The unit's model (loaded once per process, on the CPU), checked as every unit load is
    (:func:`sb3_mac.experiments.unit_files.load_unit`: its record where it has one, its spaces, its own grid)
    and against the trial's unit hash, so a file swapped since the trial was planned is refused.

    :param unit: the unit.
    :raises sb3_mac.mac.units.UnitMismatch: naming the file, what was expected and what was found.
    """
    if unit.path not in _MODELS:
        from sb3_mac.experiments.unit_files import load_unit as load_checked
        from sb3_mac.mac.units import UnitMismatch

        model = load_checked(unit.path, unit.algo, unit.role, tuple(unit.grid), recorded=None)
        if model.mac_hash != unit.digest:
            raise UnitMismatch(
                f"{unit.path}: its unit hash is {model.mac_hash}, but the trial was planned for {unit.digest}"
            )
        _MODELS[unit.path] = model
    return _MODELS[unit.path]


def controller_for(
    camera: Unit,
    navigation: Unit,
    coupling: str = "concurrent",
    options: ControllerOptions = PAPER,
    load_model: Callable[[Unit], Any] = load_unit,
) -> Any:
    """A :class:`~sb3_mac.mac.MACController` of two units.

    :param camera: the camera unit.
    :param navigation: the navigation unit.
    :param coupling: one of :data:`COUPLINGS`.
    :param options: the controller's options.
    :param load_model: gives a unit's model (default :func:`load_unit`, from its file).
    """
    from sb3_mac.mac import MACController

    return MACController(
        load_model(camera), load_model(navigation), coupling=_choice(coupling, COUPLINGS, "coupling"), options=options
    )


# ------------------------------------------------------------------------------------------ one trial
def _finite_or_none(value: float) -> float | None:
    return None if value is None or math.isnan(value) else float(value)


def approach_measurements(record: Any, robot: Robot) -> dict[str, Any]:
    """A full run's measurements, as a trial's record holds them (the navigation trials' and fine-tuning's); the
    ground-truth ones None for a robot without :func:`ground_truth`.

    :param record: the controller's :class:`~sb3_mac.mac.controller.MACRecord` of the run.
    :param robot: the robot it drove.
    """
    truth = ground_truth(robot)
    return {
        "status": record.status,
        "final_distance_cm": None if truth is None else _finite_or_none(record.final_distance_cm),
        "goal_entry_cm": None if truth is None else _finite_or_none(record.goal_entry_cm),
        "ticks": record.ticks,
        "vetoes": record.vetoes,
        "lost_events": record.lost_events,
        "search_ticks": record.search_ticks,
        "contact": None if truth is None else bool(record.contact),
    }


def run_trial(
    spec: TrialSpec, make_robot: RobotFactory | None = None, load_model: Callable[[Unit], Any] = load_unit
) -> TrialResult:
    """Run one trial.

    :param spec: the trial.
    :param make_robot: makes the robot for the trial's start; default :func:`default_factory` (the robot of the
        spec's profile in its simulator). The robot is closed when the trial is done
        (:func:`~sb3_mac.experiments.simulators.close_robot`).
    :param load_model: gives a unit's model (default :func:`load_unit`, from its file; camera and full tests).
    :return: what it measured.
    """
    from sb3_mac.experiments.simulators import close_robot

    if not isinstance(spec, TrialSpec):
        raise ValueError(f"expected a TrialSpec, got {spec!r}")
    make_robot = make_robot or default_factory(spec)
    started = time.perf_counter()
    if spec.kind == "finetune":
        # A landmark the camera cannot see leaves nothing to fine-tune on: a failed trial, not the env's error.
        found = landmark_in_view(spec.profile, spec.start.seed)
        if found:
            run_fine_tune = importlib.import_module(KIND_MODULES["finetune"]).fine_tune
            values: dict[str, Any] = {"fine_tune": run_fine_tune(spec, make_robot)}
        else:
            values = {"status": "not_found"}
    elif spec.kind == "camera":
        robot = make_robot(spec.start)
        try:
            seed_draws(spec.start.seed, (load_model(spec.camera), load_model(spec.navigation)))
            controller = controller_for(spec.camera, spec.navigation, options=spec.options, load_model=load_model)
            record = controller.align_camera(robot, max_steps=spec.max_steps)
        finally:
            close_robot(robot)
        values = {
            "status": record.status,
            "success": record.success,
            "pixel_error": _finite_or_none(record.pixel_error),
            "ticks": record.ticks,
            "vetoes": record.vetoes,
        }
    else:
        robot = make_robot(spec.start)
        try:
            if spec.kind == "baseline":
                from sb3_mac.mac.baseline import HandCodedController

                record = HandCodedController(robot.platform).run(robot, max_steps=spec.max_steps)
            else:
                seed_draws(spec.start.seed, (load_model(spec.camera), load_model(spec.navigation)))
                controller = controller_for(spec.camera, spec.navigation, spec.coupling, spec.options, load_model)
                record = controller.run(robot, max_steps=spec.max_steps)
            values = approach_measurements(record, robot)
            if spec.keep_poses:
                values["poses"] = [list(p) for p in record.trajectory.poses if p is not None]
                world = getattr(robot, "world", None)
                values["landmark_xy"] = None if world is None else [float(v) for v in world.landmark.footprint[:2]]
        finally:
            close_robot(robot)
    return TrialResult(spec.key, seconds=time.perf_counter() - started, **values)


def landmark_in_view(profile: str, seed: int = 0) -> bool:
    """Whether the profile's camera recognises the landmark straight ahead, in view (the camera test's start at
    bearing 0): False for a landmark colour no camera sees, where every search would fail.

    :param profile: a shipped profile's name (ours or MuJoCo's) or a ``.yml`` path.
    :param seed: the robot's noise seed.
    """
    from sb3_mac.experiments.simulators import camera_test_robot, close_robot, load_robot_profile
    from sb3_mac.mac import LandmarkRecognizer

    loaded = load_robot_profile(profile)
    robot = camera_test_robot(loaded, 0.0, int(seed))
    try:
        image = robot.read_image()
    finally:
        close_robot(robot)
    return bool(LandmarkRecognizer.from_profile(loaded).detect(image).visible)


# ------------------------------------------------------------------------------------------ the record
class TrialRecord(KeyedLines[TrialResult]):
    """The finished trials, one JSON line each, keyed by :attr:`TrialSpec.key`::

        {"version": TRIALS_VERSION, "key": "<spec.key>", "spec": {<TrialSpec.describe()>}, "result": {...}}

    Append-only and written by one process (the driver, :func:`~sb3_mac.experiments.robot_trial_runs.run_trials`), a
    line per finished trial, flushed at once, so an interrupted run loses at most the line it was writing. Lines
    that cannot be read (a line cut by an interruption, or a line of older code: another version) are skipped and
    counted in :attr:`skipped`. The line-file mechanics are the runs' record's
    (:class:`~sb3_mac.experiments.keyed_lines.KeyedLines`).

    :param path: the file; created (with its folder) on the first :meth:`append`.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__(path, strict=False, what="a recorded trial")

    def decode(self, entry: dict) -> tuple[str, TrialResult]:
        if entry.get("version") != TRIALS_VERSION:
            raise ValueError(f"version {entry.get('version')!r}")
        result = TrialResult.from_dict(entry["result"])
        if result.key != entry["key"]:
            raise ValueError("key mismatch")
        return result.key, result

    def encode(self, key: str, value: TrialResult) -> dict:
        return {"version": TRIALS_VERSION, "key": key, "result": value.as_dict()}

    def __contains__(self, spec: TrialSpec) -> bool:
        return spec.key in self._entries

    def get(self, spec: TrialSpec) -> TrialResult | None:
        """The recorded result of ``spec``, or None.

        :param spec: the trial.
        """
        return self._entries.get(spec.key)

    def add(self, spec: TrialSpec, result: TrialResult) -> None:
        """Keep ``result`` (written at once, one line, with the spec it was made by).

        :param spec: the trial.
        :param result: its result.
        """
        if result.key != spec.key:
            raise ValueError(f"result {result.key} is not the result of trial {spec.key}")
        self.append(spec.key, result, spec=spec.describe())
