"""biped.robot.gl: a bad MUJOCO_GL never breaks an import, the backend is found, a failed render is one error."""

import os
import subprocess
import sys
import textwrap

import pytest

from biped.errors import BipedError
from biped.robot import gl


def _clean_env(**changes: str | None) -> dict[str, str]:
    """This process's environment without the GL and display variables, then ``changes``."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    env.update({k: v for k, v in changes.items() if v is not None})
    return env


@pytest.fixture
def fresh(monkeypatch):
    """The module as in a new process: nothing chosen, nothing failed."""
    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.setattr(gl, "_failure", None)
    return gl


@pytest.mark.slow
@pytest.mark.parametrize(
    "value, argv",
    [("bogus", ["-m", "biped", "--help"]), ("\x1b[31mred", ["-c", "import biped.envs, mujoco; print('imported')"])],
    ids=["--help", "import"],
)
def test_an_unknown_mujoco_gl_is_one_warning_line_for_every_command(value, argv):
    run = subprocess.run([sys.executable, *argv], capture_output=True, text=True, env=_clean_env(MUJOCO_GL=value), timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr
    assert lines[0].startswith("biped: warning: MUJOCO_GL=") and ascii(value) in lines[0] and "\x1b" not in lines[0]
    assert "egl" in lines[0] and "osmesa" in lines[0]


def test_sanitize_keeps_every_value_mujoco_accepts(monkeypatch, capsys):
    for value in ("egl", " OSMesa ", "glfw", "disable", ""):
        monkeypatch.setenv("MUJOCO_GL", value)
        gl.sanitize_environment()
        assert os.environ["MUJOCO_GL"] == value
    import mujoco  # noqa: F401

    monkeypatch.setenv("MUJOCO_GL", "bogus")
    gl.sanitize_environment()  # mujoco is imported already here: dropped without a warning
    assert "MUJOCO_GL" not in os.environ and capsys.readouterr().err == ""


def test_valid_values_are_mujocos_own():
    assert {"egl", "osmesa", "glx", "glfw", "disable"} <= set(gl.valid_values("Linux"))
    assert "egl" not in gl.valid_values("Darwin") and "cgl" in gl.valid_values("Darwin")


def test_unset_and_headless_takes_the_first_backend_that_renders(fresh, monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(gl.platform, "system", lambda: "Linux")
    tried = []
    monkeypatch.setattr(gl, "probe", lambda name, **_: tried.append(name) or ("no EGL device" if name == "egl" else None))
    assert gl.backend() == "osmesa" and tried == ["egl", "osmesa"]
    assert gl.backend() == "osmesa" and tried == ["egl", "osmesa"]  # chosen once


def test_no_backend_is_one_error_remembered(fresh, monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(gl.platform, "system", lambda: "Linux")
    tried = []
    monkeypatch.setattr(gl, "probe", lambda name, **_: tried.append(name) or "cannot open libX.so")
    for _ in range(2):
        with pytest.raises(BipedError, match=r"^no offscreen OpenGL works here \(egl: cannot open libX.so; osmesa: .*MUJOCO_GL=egl"):
            gl.backend()
    assert tried == ["egl", "osmesa"]  # the second call did not probe again


@pytest.mark.parametrize("value, chosen", [("egl", "egl"), ("osmesa", "osmesa"), ("glfw", "mujoco")])
def test_a_set_backend_is_taken_as_given_once_it_works(fresh, monkeypatch, value, chosen):
    monkeypatch.setenv("MUJOCO_GL", value)
    tried = []
    monkeypatch.setattr(gl, "probe", lambda name, **_: tried.append(name))
    assert gl.backend() == chosen
    assert tried == ([value] if value in gl.HEADLESS else [])  # only the named one; GLFW needs no child


def test_a_set_backend_that_does_not_work_is_one_error_before_any_work(fresh, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(gl, "probe", lambda name, **_: "NullFunctionError: OSMesaCreateContextExt is undefined")
    with pytest.raises(BipedError, match=r"^MUJOCO_GL=osmesa does not work here \(osmesa: NullFunctionError: .*libosmesa6"):
        gl.backend()


def test_the_probe_reports_the_childs_error_not_its_noise():
    # an unknown PYOPENGL_PLATFORM makes mujoco.egl refuse to import: the child says so in one line
    reason = gl.probe("egl") if os.environ.get("PYOPENGL_PLATFORM") is None else None
    if reason is None:
        os.environ["PYOPENGL_PLATFORM"] = "bogus"
        try:
            reason = gl.probe("egl")
        finally:
            del os.environ["PYOPENGL_PLATFORM"]
    assert reason.startswith("ImportError: Cannot use EGL rendering platform") and "\n" not in reason


def test_disabled_rendering_is_a_clear_error(fresh, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "disable")
    with pytest.raises(BipedError, match="rendering is off.*MUJOCO_GL=egl"):
        gl.backend()


def test_a_probe_that_crashes_costs_only_the_child():
    # An unknown module for the child to import: it fails with a traceback, this process not at all.
    reason = gl.probe("no_such_backend")
    assert reason is not None and "no_such_backend" in reason


_TRAP = textwrap.dedent(
    """
    import mujoco
    from biped.errors import BipedError
    from biped.robot import gl
    from biped.robot.mjcf import build_model
    model = build_model()
    for attempt in range(3):
        try:
            gl.Renderer(model, 8, 8)
            print("rendered")
        except BipedError as error:
            print("BipedError:", error)
    try:  # the env's render goes through the same guard: refused at once, never a second try
        import gymnasium, biped.envs
        env = gymnasium.make(biped.envs.TORQUE_ID, render_mode="rgb_array")
        env.reset(seed=0)
        for attempt in range(2):
            try:
                env.render()
                print("env rendered")
            except BipedError as error:
                print("env BipedError:", error)
    except ImportError:
        print("env BipedError: (no gymnasium)")
        print("env BipedError: (no gymnasium)")
    print("alive")
    """
)


@pytest.mark.slow
def test_glfw_without_a_display_fails_once_cleanly_and_never_aborts():
    """MuJoCo's trap: GLFW on a headless machine raises FatalError, and a second try aborts Python."""
    if sys.platform != "linux":
        pytest.skip("the headless GLFW trap is Linux's")
    run = subprocess.run([sys.executable, "-c", _TRAP], capture_output=True, text=True, env=_clean_env(MUJOCO_GL="glfw"), timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    lines = run.stdout.strip().splitlines()
    assert lines[-1] == "alive" and len(lines) == 6
    if lines[0] != "rendered":  # (a machine whose GLFW can make a hidden window renders)
        assert len(set(lines[:3])) == 1 and lines[0].startswith("BipedError: MuJoCo could not create an offscreen OpenGL context")
        assert "MUJOCO_GL=egl" in lines[0]
        assert lines[3:5] == ["env " + lines[0]] * 2 or lines[3].endswith("(no gymnasium)")


_RENDER = textwrap.dedent(
    """
    import numpy as np
    from biped.errors import BipedError
    from biped.robot import gl
    from biped.robot.mjcf import build_model
    import mujoco
    model = build_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, camera)
    try:
        with gl.Renderer(model, 90, 160) as renderer:
            renderer.update_scene(data, camera)
            image = renderer.render()
    except BipedError as error:
        print("NO-GL", error)
        raise SystemExit(0)
    assert image.shape == (90, 160, 3) and image.dtype == np.uint8 and image.std() > 5
    print("RENDERED", gl.backend())
    """
)


@pytest.mark.slow
def test_unset_on_a_headless_machine_renders_or_says_why():
    run = subprocess.run([sys.executable, "-c", _RENDER], capture_output=True, text=True, env=_clean_env(), timeout=300)
    assert run.returncode == 0 and run.stderr == "", run.stderr[-2000:]
    if run.stdout.startswith("NO-GL"):
        assert "no offscreen OpenGL works here" in run.stdout and "libosmesa6" in run.stdout
        pytest.skip(run.stdout.strip())
    assert run.stdout.split()[:1] == ["RENDERED"] and run.stdout.split()[1] in gl.HEADLESS


def test_renderer_refuses_sizes_beyond_the_buffer(fresh, monkeypatch):
    from biped.robot.mjcf import build_model

    monkeypatch.setattr(gl, "_chosen", "egl")  # never reached: the size is checked first
    model = build_model()
    for width in (0, 10_000, 1.5, True):
        with pytest.raises(BipedError, match="width must be a whole number of pixels"):
            gl.Renderer(model, 10, width)
