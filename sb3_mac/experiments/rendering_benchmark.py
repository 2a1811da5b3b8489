"""Rendering and stepping speed of the robots' cameras and bases, our own simulator's and MuJoCo's side by side
(``scripts/benchmark_rendering.py``, ``docs/rendering_benchmark.md``).

Per robot, in one process and one run, every measurement repeated (the machine may be shared: median, min, max):

- rendering: one camera action (cycling tilt up, pan left, tilt down, pan right, so the head really moves) and one
  image per frame, :func:`frames_per_second`;
- rendering + recognition: the same and the MAC layer's landmark recognition
  (:meth:`sb3_mac.mac.LandmarkRecognizer.detect`, the profile's thresholds) per frame;
- stepping: base actions per second (turning left and right in turn, no image), :func:`base_actions_per_second`.

A shipped profile of our simulator (:func:`mac_envs.robots.known_profiles`) runs a
:class:`mac_envs.robots.SimulatedRobot`; a MuJoCo profile (:func:`mac_envs.mujoco_robots.known_mujoco_profiles`) a
:class:`mac_envs.mujoco_robots.MujocoRobot`, with the profile's own cheap visual settings: both made by
:func:`sb3_mac.experiments.simulators.make_robot` (and :func:`~sb3_mac.experiments.simulators.simulator_of` says
which), as every experiment makes them. The MuJoCo robots' ratio
to ours is taken at the same image size (the MuJoCo minibot's 172x143 against the Aibo's, the MuJoCo PeopleBot's
460x350 against the PeopleBot's).
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_mac.experiments.simulators import close_robot, make_robot, simulator_of

#: The targets, frames/s, and what they are of: our simulator's of rendering alone, MuJoCo's of rendering plus
#: recognition (issue 31).
TARGETS: dict[str, tuple[float, str]] = {
    "aibo": (1000.0, "rendering"),
    "peoplebot": (200.0, "rendering"),
    "mujoco-minibot": (200.0, "rendering + recognition"),
    "mujoco-peoplebot": (100.0, "rendering + recognition"),
}
_HEAD_CYCLE = (0, 2, 1, 3)
#: Frames each measurement renders before it starts the clock.
WARM_UP_FRAMES = 20
_TURNS = (2, 3)


def _robot(name: str, seed: int = 0) -> Any:
    """The robot of profile ``name`` in its simulator, the landmark 1.5 m ahead, 5 degrees left."""
    return make_robot(name, bearing_deg=5.0, seed=seed)


def frames_per_second(name: str, frames: int, recognition: bool, seed: int = 0) -> float:
    """One measurement: ``frames`` camera actions and images (and recognitions) on a fresh robot, per second."""
    from sb3_mac.mac import LandmarkRecognizer

    robot = _robot(name, seed)
    recognizer = LandmarkRecognizer.from_profile(robot.platform)
    recognise: Callable[[Any], object] | None = recognizer.detect if recognition else None
    for i in range(WARM_UP_FRAMES):  # the first frames open the renderer and compile its shaders: not timed
        robot.command_pan_tilt(_HEAD_CYCLE[i % 4])
        recognizer.detect(robot.read_image())
    start = time.perf_counter()
    for i in range(frames):
        robot.command_pan_tilt(_HEAD_CYCLE[i % 4])
        image = robot.read_image()
        if recognise is not None:
            recognise(image)
    seconds = time.perf_counter() - start
    close_robot(robot)
    return frames / seconds


def base_actions_per_second(name: str, actions: int, seed: int = 0) -> float:
    """One measurement: ``actions`` base actions (turning left and right in turn) on a fresh robot, per second."""
    robot = _robot(name, seed)
    start = time.perf_counter()
    for i in range(actions):
        robot.command_base(_TURNS[i % 2])
    seconds = time.perf_counter() - start
    close_robot(robot)
    return actions / seconds


@dataclass(frozen=True)
class Measurement:
    """One robot's measurements (each a list over the repeats).

    :param robot: the profile's name.
    :param simulator: ``"ours"`` or ``"MuJoCo"``.
    :param image_size: ``(width, height)``.
    :param rendering: frames/s of rendering.
    :param recognition: frames/s of rendering + recognition.
    :param stepping: base actions/s.
    """

    robot: str
    simulator: str
    image_size: tuple[int, int]
    rendering: tuple[float, ...]
    recognition: tuple[float, ...]
    stepping: tuple[float, ...]


def measure(
    names: Sequence[str], frames: int, repeats: int, progress: Callable[[str], None] | None = None
) -> list[Measurement]:
    """Every robot's measurements, ``repeats`` of each, in this process. The repeats go round the robots in turn (one
    of each robot's kinds, then the next robot's, ...; rendering and rendering + recognition first in turn), so that a
    load on a shared machine falls on all of them alike.

    :param names: profile names (ours or MuJoCo's, see :func:`simulator_of`).
    :param frames: frames (and base actions) per measurement, >= 1.
    :param repeats: measurements per robot and kind, >= 1.
    :param progress: called with a line saying which round is being measured.
    """
    for what, value in (("frames", frames), ("repeats", repeats)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{what} must be an integer >= 1, got {value!r}")
    simulators = {name: simulator_of(name) for name in names}  # an unknown name fails before any measurement
    sizes = {}
    for name in names:
        robot = _robot(name)
        sizes[name] = tuple(robot.platform.camera.image_size)
        close_robot(robot)
    runs: dict[str, dict[str, list[float]]] = {
        name: {"rendering": [], "recognition": [], "stepping": []} for name in names
    }
    for seed in range(repeats):
        if progress is not None:
            progress(f"round {seed + 1} of {repeats}")
        for name in names:
            for recognition in (False, True) if seed % 2 == 0 else (True, False):  # neither kind always first
                runs[name]["recognition" if recognition else "rendering"].append(
                    frames_per_second(name, frames, recognition, seed)
                )
            runs[name]["stepping"].append(base_actions_per_second(name, frames, seed))
    return [
        Measurement(name, simulators[name], sizes[name], *(tuple(runs[name][kind]) for kind in runs[name]))
        for name in names
    ]


def _spread(values: Sequence[float]) -> str:
    return f"{statistics.median(values):.0f} ({min(values):.0f}-{max(values):.0f})"


def results_table(results: Sequence[Measurement]) -> list[str]:
    """The markdown table: per robot its frames/s and base actions/s (median, min-max), its target, and for a MuJoCo
    robot its rendering + recognition against our simulator's at the same image size."""
    ours = {m.image_size: m for m in results if m.simulator == "ours"}
    lines = [
        "| robot | simulator | image | rendering: frames/s | rendering + recognition: frames/s | target | "
        "MuJoCo / ours (same image, with recognition) | base actions/s |",
        "|---|---|---|---:|---:|---|---:|---:|",
    ]
    for m in results:
        target = TARGETS.get(m.robot)
        met = ""
        if target is not None:
            value = statistics.median(m.rendering if target[1] == "rendering" else m.recognition)
            met = " (met)" if value >= target[0] else " (**missed**)"
        target_text = f">= {target[0]:.0f}, {target[1]}{met}" if target else "-"
        ratio = "-"
        if m.simulator == "MuJoCo" and m.image_size in ours:
            reference = ours[m.image_size]
            ratio = (
                f"{statistics.median(m.recognition) / statistics.median(reference.recognition):.2f} "
                f"(vs {reference.robot})"
            )
        width, height = m.image_size
        lines.append(
            f"| {m.robot} | {m.simulator} | {width}x{height} | {_spread(m.rendering)} | {_spread(m.recognition)} "
            f"| {target_text} | {ratio} | {_spread(m.stepping)} |"
        )
    return lines


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def environment() -> dict[str, str]:
    """What the numbers were measured on: the CPU, MuJoCo's version, its headless backend and its OpenGL renderer."""
    info = {"CPU": f"{_cpu_name()}, {os.cpu_count()} logical cores ({platform.machine()})"}
    if hasattr(os, "getloadavg"):
        info["load average when it ended"] = ", ".join(f"{v:.1f}" for v in os.getloadavg()) + " (1, 5, 15 min)"
    try:
        from mac_envs.mujoco_robots import MujocoRobot
        from mac_envs.mujoco_robots.backend import load_mujoco, mujoco_backend

        mujoco = load_mujoco()
        robot = MujocoRobot("mujoco-minibot")
        robot.read_image()  # its OpenGL context is current now
        from OpenGL import GL

        renderer = GL.glGetString(GL.GL_RENDERER)
        robot.close()
        info["mujoco"] = mujoco.__version__
        info["backend"] = f"MUJOCO_GL={mujoco_backend()}"
        info["OpenGL renderer"] = renderer.decode() if isinstance(renderer, bytes) else str(renderer)
    except Exception as error:  # the document still reports our simulator's numbers
        info["mujoco"] = f"not available ({type(error).__name__}: {error})"
    return info


def rendering_document(results: Sequence[Measurement], command: str, frames: int, repeats: int) -> str:
    """``docs/rendering_benchmark.md``: the table, what was measured and on what.

    :param results: from :func:`measure`.
    :param command: the command that made it.
    :param frames: frames per measurement.
    :param repeats: measurements per robot and kind.
    """
    info = environment()
    about = "; ".join(f"{key}: {value}" for key, value in info.items())
    return (
        "# Rendering and stepping speed of the robots\n\n"
        f"Generated by `{command}`, in one process: our own ray-cast simulator's robots and the MuJoCo robots "
        f"(`mac_envs.mujoco_robots`, each with its profile's cheap visual settings: no shadows, no multisampling) side "
        f"by side. Per robot {repeats} measurements of {frames} frames each, taken in rounds over all the robots (so "
        f"a load on the machine falls on all of them alike), median (min-max): a frame is one camera "
        "action (the head really moves; in MuJoCo that is the head's physics too) and one image, with the MAC layer's "
        "landmark recognition (`LandmarkRecognizer.detect`) in the second column; base actions/s are turns, no image "
        "(in MuJoCo the physics of one control period, `base.tick_s` of simulated time). The machine is shared with "
        f"other jobs, hence the spread.\n\nMeasured on: {about}.\n\n"
        + "\n".join(results_table(results))
        + "\n\nMuJoCo's frames are bit-identical only on the same rasteriser: EGL and OSMesa on one machine's Mesa "
        "(both llvmpipe) give the same pixels (`tests/test_mujoco_robot.py` checks it where both are installed); a "
        "GPU's EGL or another Mesa version differs in its rounding, so runs are compared by their measures, never "
        "by their pixels.\n"
    )
