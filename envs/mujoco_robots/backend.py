"""MuJoCo's headless OpenGL backend, chosen once per process before ``mujoco`` is first imported.

MuJoCo reads ``MUJOCO_GL`` when it is imported (``mujoco.gl_context``) and PyOpenGL fixes its platform
(``PYOPENGL_PLATFORM``) when it is imported, so a backend cannot be swapped later in the same process. Hence
:func:`load_mujoco` tries each backend of :data:`HEADLESS_BACKENDS` in a short child process first (it
imports MuJoCo with that backend and renders an 8x8 frame), then sets ``MUJOCO_GL`` (and so every child of
this process inherits the choice without probing again) and imports ``mujoco``:

- ``egl``: EGL, on a GPU's driver or on Mesa's software rasteriser (llvmpipe) where there is no GPU;
- ``osmesa``: Mesa's off-screen rasteriser, where EGL is missing.

A ``MUJOCO_GL`` set by the user is used as it is (no probe). A machine with neither backend gets a
:class:`HeadlessRenderingError` that names what to install.

Frames are bit-identical only on the same rasteriser: EGL and OSMesa on one machine's Mesa (both llvmpipe) give
the same pixels (``tests/test_mujoco_robot.py`` checks it where both are installed); a GPU's EGL or another Mesa
version rounds and blends differently, so results are compared by their measures, never by their pixels.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from types import ModuleType

#: The headless backends, in the order they are tried.
HEADLESS_BACKENDS = ("egl", "osmesa")
#: The values of ``MUJOCO_GL`` that MuJoCo accepts on Linux (besides the "disable" family).
KNOWN_BACKENDS = ("egl", "osmesa", "glfw", "glx")
#: What to install for each backend (Debian/Ubuntu; Fedora's names in brackets).
INSTALL_HINTS = {
    "egl": "EGL with Mesa's software rasteriser: apt-get install libegl1 libgl1-mesa-dri "
    "(dnf install mesa-libEGL mesa-dri-drivers), or a GPU driver that provides libEGL",
    "osmesa": "OSMesa: apt-get install libosmesa6 (dnf install mesa-libOSMesa)",
}
#: Seconds a probe may take (importing MuJoCo and rendering one tiny frame takes about one).
PROBE_TIMEOUT_S = 120.0

#: The child process of a probe: import MuJoCo with the backend in ``MUJOCO_GL`` and render an 8x8 frame.
_PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string(
    '<mujoco><visual><quality shadowsize="0" offsamples="0"/></visual><worldbody><light pos="0 0 2"/>'
    '<geom type="sphere" size="0.5" rgba="1 0.5 0 1"/></worldbody></mujoco>')
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
renderer = mujoco.Renderer(model, 8, 8)
renderer.update_scene(data)
frame = renderer.render()
renderer.close()
assert frame.shape == (8, 8, 3) and frame.any(), "the frame is empty"
print("ok")
"""


class HeadlessRenderingError(RuntimeError):
    """No headless OpenGL backend works here: the message names what was tried and what to install."""


def probe(backend: str) -> str | None:
    """Whether MuJoCo renders with ``backend`` here: None if it does, else why not (the child's last error line).

    :param backend: one of :data:`KNOWN_BACKENDS`.
    """
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["MUJOCO_GL"] = backend
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=PROBE_TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        return f"the probe took over {PROBE_TIMEOUT_S:.0f} s"
    if proc.returncode == 0 and proc.stdout.strip().endswith("ok"):
        return None
    lines = [line.strip() for line in (proc.stderr or proc.stdout).splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def choose_backend(try_backend: Callable[[str], str | None] = probe) -> str:
    """The headless backend for this process: ``MUJOCO_GL`` if set (checked, not probed), else
    ``PYOPENGL_PLATFORM`` if that names a headless backend, else the first of :data:`HEADLESS_BACKENDS` that
    renders (``try_backend`` returns None for it).

    :param try_backend: tells why a backend does not work (None if it does); default :func:`probe`.
    :raises HeadlessRenderingError: ``MUJOCO_GL`` names no backend, or none works; naming what to install.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    pyopengl = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    if not requested and pyopengl in HEADLESS_BACKENDS:
        return pyopengl  # PyOpenGL is fixed to it: MuJoCo can use no other
    if requested:
        if requested not in KNOWN_BACKENDS:
            raise HeadlessRenderingError(
                f"MUJOCO_GL is {os.environ['MUJOCO_GL']!r}; expected one of {', '.join(KNOWN_BACKENDS)} "
                f"(or unset it to choose {' or '.join(HEADLESS_BACKENDS)} automatically)"
            )
        return requested
    reasons = {}
    for backend in HEADLESS_BACKENDS:
        reason = try_backend(backend)
        if reason is None:
            return backend
        reasons[backend] = reason
    tried = "; ".join(f"{backend}: {reason}" for backend, reason in reasons.items())
    install = "; or ".join(INSTALL_HINTS[backend] for backend in HEADLESS_BACKENDS)
    raise HeadlessRenderingError(
        f"MuJoCo cannot render headless here: neither EGL nor OSMesa works ({tried}). Install {install}. "
        f"Then run again (or set MUJOCO_GL to a backend that works)."
    )


def mujoco_backend() -> str | None:
    """The backend the imported ``mujoco`` renders with (``MUJOCO_GL``), or None before :func:`load_mujoco`."""
    if "mujoco" not in sys.modules:
        return None
    return os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"


def load_mujoco(try_backend: Callable[[str], str | None] = probe) -> ModuleType:
    """The ``mujoco`` module, imported with a headless backend (see the module docstring).

    :param try_backend: see :func:`choose_backend`.
    :raises ImportError: ``mujoco`` is not installed (naming the extra that installs it).
    :raises HeadlessRenderingError: no headless backend works (naming what to install).
    """
    if "mujoco" not in sys.modules:
        try:
            import importlib.util

            found = importlib.util.find_spec("mujoco") is not None
        except ValueError:
            found = False
        if not found:
            raise ImportError(
                "the MuJoCo robots need the 'mujoco' package (>=3.14,<4): install sb3-mac's mujoco extra, "
                "pip install -e '.[mujoco]' (scripts/setup.sh does)"
            )
        os.environ["MUJOCO_GL"] = choose_backend(try_backend)
    import mujoco

    return mujoco
