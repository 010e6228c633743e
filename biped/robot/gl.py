"""OpenGL for MuJoCo's offscreen renderer: chosen once, never crashing an import or the interpreter.

MuJoCo picks its OpenGL platform from ``MUJOCO_GL`` when ``mujoco`` is
first imported, and two of its choices are traps:

* an unknown value (``MUJOCO_GL=bogus``) makes ``import mujoco`` raise, so
  every biped command would die with a traceback, ``biped --help``
  included.  :func:`sanitize_environment`, called by ``biped/__init__.py``
  before anything imports MuJoCo, drops such a value with one warning line
  on stderr.
* unset on a machine without a display, it takes GLFW, which cannot make a
  context there: ``mujoco.Renderer`` raises ``mujoco.FatalError`` ("an
  OpenGL platform library has not been loaded") and a second try aborts the
  interpreter.

So biped renders through :class:`Renderer` here, which does not rely on
MuJoCo's import-time choice.  The backend (:func:`backend`) is

* the one ``MUJOCO_GL`` names: ``egl`` or ``osmesa`` once it has made a
  context in a child process (so a missing library is one clear error before
  any work, not a traceback after it), MuJoCo's own default for
  ``glfw``/``glx``; ``disable`` means no rendering;
* unset, on Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY``: the first of
  EGL (a GPU driver or Mesa, Debian ``libegl1``) and OSMesa (Debian
  ``libosmesa6``) that can render a frame in a child process (about a
  second, once per process); a crash there costs only the child;
* unset elsewhere: MuJoCo's default (GLFW with a display, CGL, WGL).

The first failure to make a context is remembered: every later attempt in
the process raises the same :class:`~biped.errors.BipedError` at once,
without touching OpenGL again.  The envs' ``render``,
:func:`biped.viz.animation.render_mujoco` and ``biped walk --video`` all
render through here.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from typing import Any

from biped.errors import BipedError

#: The values of MUJOCO_GL that turn MuJoCo's rendering off.
DISABLED = ("disable", "disabled", "off", "false", "0")
#: Offscreen backends tried, in order, when MUJOCO_GL is unset on a headless Linux.
HEADLESS = ("egl", "osmesa")
_HOW = (
    "set MUJOCO_GL=egl (a GPU driver or Mesa, Debian libegl1 libegl-mesa0) or MUJOCO_GL=osmesa "
    "(Debian libosmesa6) before starting Python"
)
_PROBE_TIMEOUT = 60.0  # s for the child that tries a backend (a cold import of mujoco takes ~2 s under load)
# The child: makes a context with one backend and one MjrContext of an empty model, then says
# how it went on stdout and leaves at once (a failed GLContext's __del__ would print a traceback).
_PROBE = (
    "import os, sys\n"
    "try:\n"
    "    import importlib, mujoco\n"
    "    gl = importlib.import_module('mujoco.' + sys.argv[1]).GLContext(8, 8)\n"
    "    gl.make_current()\n"
    "    ctx = mujoco.MjrContext(mujoco.MjModel.from_xml_string('<mujoco/>'), mujoco.mjtFontScale.mjFONTSCALE_150.value)\n"
    "    ctx.free(); gl.free()\n"
    "    print('ok', flush=True)\n"
    "except BaseException as error:\n"
    "    print('error', type(error).__name__ + ':', ' '.join(str(error).split())[:300], flush=True)\n"
    "os._exit(0)\n"
)

_chosen: str | None = None  # the backend once chosen: "egl", "osmesa" or "mujoco" (MuJoCo's own)
_failure: str | None = None  # the BipedError message of the first failure, repeated ever after


def valid_values(system: str | None = None) -> tuple[str, ...]:
    """The values of MUJOCO_GL that ``import mujoco`` accepts on ``system`` (default this one)."""
    system = system or platform.system()
    values = ("enable", "enabled", "on", "true", "1", "glfw", "", *DISABLED)
    extra = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}
    return values + extra.get(system, ())


def sanitize_environment() -> None:
    """Drops a MUJOCO_GL that would make ``import mujoco`` raise, with one warning line on stderr.

    Call it before ``mujoco`` is imported (``biped/__init__.py`` does); a
    dropped value is removed from ``os.environ``, so child processes neither
    fail nor warn again.
    """
    value = os.environ.get("MUJOCO_GL")
    if value is None or value.strip().lower() in valid_values():
        return
    del os.environ["MUJOCO_GL"]
    if "mujoco" not in sys.modules:  # otherwise its import has accepted it already
        known = ", ".join(v for v in valid_values() if v in ("egl", "osmesa", "glfw", "glx", "wgl", "cgl", "disable"))
        print(
            f"biped: warning: MUJOCO_GL={ascii(value)} is not an OpenGL backend MuJoCo knows ({known}); "
            "ignoring it (unset it, or set one of those)",
            file=sys.stderr,
        )


def _headless() -> bool:
    return platform.system() == "Linux" and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def probe(name: str, *, timeout: float = _PROBE_TIMEOUT) -> str | None:
    """Tries the offscreen backend ``name`` ("egl" or "osmesa") in a child process.

    Returns:
      None if it made a context, else the child's last line of error (or how it ended).
    """
    # The child imports mujoco with this backend; PYOPENGL_PLATFORM stays as this process has it,
    # since this process's import of the backend will meet it too.
    env = {**os.environ, "MUJOCO_GL": name}
    try:
        run = subprocess.run([sys.executable, "-c", _PROBE, name], capture_output=True, text=True, env=env, timeout=timeout)
    except (OSError, subprocess.SubprocessError) as error:
        return f"the probe could not run ({type(error).__name__})"
    said = run.stdout.strip().splitlines()
    if run.returncode == 0 and said and said[-1] == "ok":
        return None
    if said and said[-1].startswith("error "):
        return said[-1][len("error ") :]
    lines = [line.strip() for line in run.stderr.splitlines() if line.strip()]  # it crashed
    return lines[-1] if lines else f"the probe ended with exit code {run.returncode}"


def backend() -> str:
    """The OpenGL backend biped renders with: "egl", "osmesa" or "mujoco" (MuJoCo's own choice).

    Chosen once per process (see the module docstring).

    Raises:
      BipedError: if rendering is off (MUJOCO_GL=disable), if no backend
        works here, or if an earlier attempt to render failed.
    """
    global _chosen, _failure
    if _failure is not None:
        raise BipedError(_failure)
    if _chosen is not None:
        return _chosen
    value = os.environ.get("MUJOCO_GL", "").strip().lower()
    if value in DISABLED:
        _failure = f"MuJoCo rendering is off (MUJOCO_GL={value}); {_HOW}"
        raise BipedError(_failure)
    if value and value not in HEADLESS or not value and not _headless():
        _chosen = "mujoco"
    else:  # the offscreen backends are tried in a child first, the one named or each in turn
        reasons = []
        for name in (value,) if value else HEADLESS:
            reason = probe(name)
            if reason is None:
                _chosen = name
                break
            reasons.append(f"{name}: {reason}")
        else:
            tried = f"MUJOCO_GL={value} does not work here" if value else "no offscreen OpenGL works here"
            _failure = f"{tried} ({'; '.join(reasons)}); {_HOW}"
            raise BipedError(_failure)
    return _chosen


def _context_class() -> Any:
    """The GLContext class of the chosen backend (None for a platform without one)."""
    import importlib

    import mujoco

    name = backend()
    cls = getattr(mujoco, "GLContext", None) if name == "mujoco" else importlib.import_module(f"mujoco.{name}").GLContext
    if not isinstance(cls, type):
        return cls
    # As mujoco.Renderer does: the Renderer frees its context itself, and a context whose
    # __init__ failed must not print a traceback from its __del__ later.
    return type(f"_Owned{cls.__name__}", (cls,), {"__del__": lambda self: None})


def _fail(error: BaseException) -> BipedError:
    """Remembers a failure to make a context and returns its BipedError."""
    global _failure
    detail = str(error).splitlines()[0] if str(error).strip() else type(error).__name__
    setting = os.environ.get("MUJOCO_GL") or "unset"
    _failure = f"MuJoCo could not create an offscreen OpenGL context (backend {_chosen}, MUJOCO_GL={setting}): {detail}; {_HOW}"
    return BipedError(_failure)


class Renderer:
    """MuJoCo's offscreen renderer on the backend of :func:`backend`; a context manager.

    Like ``mujoco.Renderer`` (``scene``, ``update_scene``, ``render``,
    ``close``), but any failure to make the context is one BipedError, and
    after one failure no later Renderer tries again.

    Args:
      model: the MjModel to draw.
      height, width: the image size in pixels, at most the model's offscreen
        buffer (``<visual><global offheight offwidth>``).

    Raises:
      BipedError: if no OpenGL context can be made (see :func:`backend`), or
        the size is not a positive int within the buffer.
    """

    def __init__(self, model: Any, height: int, width: int):
        import mujoco

        for name, value, limit in (("width", width, model.vis.global_.offwidth), ("height", height, model.vis.global_.offheight)):
            if isinstance(value, bool) or not isinstance(value, int) or not 0 < value <= limit:
                raise BipedError(f"the image {name} must be a whole number of pixels in 1..{limit} (the model's offscreen buffer), got {value!r}")
        self._gl = self._context = None
        backend()  # a BipedError of its own where none works
        try:
            context_class = _context_class()  # importing the backend can fail too (PYOPENGL_PLATFORM, a missing library)
            if context_class is not None:
                self._gl = context_class(width, height)
                self._gl.make_current()
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        except Exception as error:  # ImportError, RuntimeError, mujoco.FatalError ... of the GL backends
            self._free()
            raise _fail(error) from None
        self._model = model
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._option = mujoco.MjvOption()
        self.scene = mujoco.MjvScene(model, maxgeom=10000)
        self.height, self.width = height, width

    def update_scene(self, data: Any, camera: Any) -> None:
        """Fills :attr:`scene` with ``data``'s bodies as ``camera`` (an MjvCamera) sees them."""
        import mujoco

        mujoco.mjv_updateScene(self._model, data, self._option, None, camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene)

    def render(self) -> Any:
        """The scene as a (height, width, 3) uint8 image, top row first."""
        import mujoco
        import numpy as np

        if self._context is None:
            raise BipedError("this renderer is closed; make a new one")
        if self._gl is not None:
            self._gl.make_current()
        mujoco.mjr_render(self._rect, self.scene, self._context)
        pixels = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(pixels, None, self._rect, self._context)
        return np.flipud(pixels).copy()

    def _free(self) -> None:
        if self._gl is not None:
            try:
                self._gl.make_current()
            except Exception:  # a context that never worked
                pass
        if self._context is not None:
            self._context.free()
        if self._gl is not None:
            try:
                self._gl.free()
            except Exception:
                pass
        self._gl = self._context = None

    def close(self) -> None:
        """Frees the OpenGL context (idempotent)."""
        self._free()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
