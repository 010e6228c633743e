"""Tests of biped.viz: stick points, filmstrips, animations (no display, no GL needed)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from PIL import Image

from _images import assert_drawn, leg_columns, png_pixels
from biped.errors import BipedError
from biped.robot.mjcf import SIDES, build_model
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate
from biped.sim.trajectory import Trajectory
from biped.viz import animation, filmstrip, stick


@pytest.fixture(scope="module")
def walk() -> Trajectory:
    return simulate("walker")


@pytest.fixture(scope="module")
def fall() -> Trajectory:
    traj = simulate("p0")
    assert traj.summary["fell"]
    return traj


def _head(traj: Trajectory, seconds: float) -> Trajectory:
    """The first ``seconds`` of a trajectory."""
    n = int(np.searchsorted(traj.time, seconds)) + 1
    sliced = {
        f.name: getattr(traj, f.name)[:n]
        for f in dataclasses.fields(traj)
        if isinstance(getattr(traj, f.name), np.ndarray)
    }
    return dataclasses.replace(traj, **sliced)


# --- stick points -----------------------------------------------------------


def test_stick_points_are_mujocos_body_and_site_positions(walk):
    points = stick.stick_points(walk)
    n = len(walk.time)
    assert set(points) == set(stick.POINT_NAMES)
    assert all(p.shape == (n, 2) for p in points.values())
    model = build_model()
    data = mujoco.MjData(model)
    for i in (0, n // 3, n - 1):
        data.qpos[:] = walk.qpos[i]
        mujoco.mj_kinematics(model, data)
        for side in SIDES:
            for point in ("ankle", "heel", "toe"):
                np.testing.assert_allclose(points[f"{point}_{side}"][i], data.site(f"{point}_{side}").xpos[[0, 2]],
                                           atol=1e-12)
            np.testing.assert_allclose(points[f"knee_{side}"][i], data.body(f"shank_{side}").xpos[[0, 2]], atol=1e-12)
            np.testing.assert_allclose(points[f"hip_{side}"][i], data.body(f"thigh_{side}").xpos[[0, 2]], atol=1e-12)
        np.testing.assert_allclose(points["torso_com"][i], data.site("torso_com").xpos[[0, 2]], atol=1e-12)
        np.testing.assert_allclose(points["hip"][i], walk.qpos[i, [0, 1]], atol=1e-12)


def test_flat_support_foot_at_start_is_on_the_ground(walk):
    spec = RobotSpec()
    points = stick.stick_points(walk)
    assert walk.support[0] == 0  # the right leg supports, its foot flat
    for point in ("heel_right", "toe_right"):
        assert abs(points[point][0, 1]) < 0.006  # contact-sphere centres: one radius (5 mm) up
    assert points["ankle_right"][0, 1] == pytest.approx(spec.ankle_height, abs=0.006)
    # The torso is upright at t = 0: its top is torso_height above the hip.
    np.testing.assert_allclose(points["torso_top"][0] - points["hip"][0], [0.0, spec.torso_height], atol=1e-9)
    assert points["toe_right"][0, 0] > points["heel_right"][0, 0]  # facing +x


def test_stick_points_need_qpos(walk):
    light = dataclasses.replace(walk, qpos=None)
    with pytest.raises(BipedError, match="record='full'"):
        stick.stick_points(light)


def test_draw_stick_uses_two_leg_colours_and_marks_support(walk):
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    points = stick.stick_points(walk)
    figure = stick.draw_stick(ax, points, 0, support=int(walk.support[0]))
    right, left = figure.legs["right"], figure.legs["left"]
    assert to_rgba(right.get_color()) != to_rgba(left.get_color())
    np.testing.assert_allclose(np.c_[right.get_data()], [points["hip"][0], points["knee_right"][0],
                                                         points["ankle_right"][0]])
    assert figure.feet["right"].get_facecolor()[3] > 0  # the support foot is filled
    assert figure.feet["left"].get_facecolor()[3] == 0
    assert len(figure.support_marker.get_xdata()) == 1
    fig.canvas.draw()


# --- filmstrips -------------------------------------------------------------


def test_frame_indices_are_even_in_time_and_end_at_the_last_tick(walk):
    index = filmstrip.frame_indices(walk)
    assert len(index) == 12 and index[0] == 0 and index[-1] == len(walk.time) - 1
    assert np.ptp(np.diff(walk.time[index])) < 0.01
    every = filmstrip.frame_indices(walk, every=1.0)
    np.testing.assert_allclose(walk.time[every], [0, 1, 2, 3, 4, 5, walk.time[-1]], atol=0.0015)
    assert len(filmstrip.frame_indices(walk, every=0.5)) == 12  # 5.496 s replaces the tick at 5.5 s
    with pytest.raises(BipedError, match="either"):
        filmstrip.frame_indices(walk, n_frames=5, every=1.0)
    with pytest.raises(BipedError, match="n_frames"):
        filmstrip.frame_indices(walk, n_frames=0)


@pytest.mark.slow
def test_filmstrip_writes_a_wide_png(walk, tmp_path):
    path = filmstrip.filmstrip(walk, tmp_path / "strip" / "walk.png", n_frames=8)
    pixels = png_pixels(path)
    height, width, _ = pixels.shape
    assert 1000 <= width <= 4000 and 300 <= height <= 1500
    assert width > 2 * height  # a strip along the ground
    assert_drawn(pixels)
    for side in ("right", "left"):  # both legs, red and blue, from the strip's start to its end: the robot walked
        columns = leg_columns(pixels, side)
        assert columns.size > 200 and columns.min() < 0.2 * width and columns.max() > 0.8 * width, side


def test_fall_filmstrip_ends_at_the_fall(fall, tmp_path):
    index = filmstrip.frame_indices(fall, every=0.5)
    assert fall.time[index[-1]] == pytest.approx(fall.summary["balance_time_s"], abs=0.004)
    path = filmstrip.filmstrip(fall, tmp_path / "fall.png", every=0.5, title="p0")
    with Image.open(path) as image:
        assert min(image.size) > 200


@pytest.mark.slow
def test_before_after_filmstrip_has_two_rows(fall, walk, tmp_path):
    single = filmstrip.filmstrip(walk, tmp_path / "one.png")
    both = filmstrip.before_after_filmstrip(fall, walk, tmp_path / "fig6.png", title="Fig. 6")
    with Image.open(single) as one, Image.open(both) as two:
        assert two.size[1] > 1.6 * one.size[1]
        assert abs(two.size[0] - one.size[0]) < 0.2 * one.size[0]
    pixels = png_pixels(both)
    for row in (pixels[: pixels.shape[0] // 2], pixels[pixels.shape[0] // 2 :]):  # (a) the fall, (b) the walk
        assert_drawn(row)
        assert leg_columns(row, "right").size > 100 and leg_columns(row, "left").size > 100
    with pytest.raises(BipedError):
        filmstrip.before_after_filmstrip(fall, walk, tmp_path / "x.png", n_frames=4, every=1.0)


# --- animation --------------------------------------------------------------


def _gif_frames(path) -> int:
    with Image.open(path) as image:
        assert image.format == "GIF"
        return image.n_frames


@pytest.mark.parametrize("fps, speed", [(25, 1.0), (10, 2.0)])
def test_animate_writes_one_gif_frame_per_frame_time(fall, tmp_path, fps, speed):
    path = animation.animate(fall, tmp_path / "fall.gif", fps=fps, speed=speed)
    span = fall.time[-1] - fall.time[0]
    expected = int(round(span * fps / speed)) + 1
    assert _gif_frames(path) == expected
    assert len(animation.frame_times(fall.time[0], fall.time[-1], fps=fps, speed=speed)) == expected


def test_animation_frames_follow_the_robot(walk, tmp_path):
    short = _head(walk, 1.0)
    path = animation.animate(short, tmp_path / "walk.gif", fps=10, width=320, height=180)
    with Image.open(path) as image:
        assert image.size == (320, 180) and image.n_frames == 11
        image.seek(0)
        first = np.asarray(image.convert("RGB"), dtype=int)
        image.seek(image.n_frames - 1)
        last = np.asarray(image.convert("RGB"), dtype=int)
    assert np.abs(first - last).sum() > 0

    def robot_columns(frame):  # columns holding red or blue leg pixels
        red = (frame[..., 0] > 150) & (frame[..., 1] < 90) & (frame[..., 2] < 90)
        blue = (frame[..., 2] > 130) & (frame[..., 0] < 90)
        return np.flatnonzero((red | blue)[: int(0.85 * frame.shape[0])].any(axis=0))

    for frame in (first, last):  # the camera keeps the robot near the middle
        columns = robot_columns(frame)
        assert columns.size and abs(columns.mean() - 160) < 60


def test_mp4_needs_ffmpeg_or_works(fall, tmp_path):
    target = tmp_path / "fall.mp4"
    if animation._ffmpeg() is None:
        with pytest.raises(BipedError, match=r"\.gif"):
            animation.animate(fall, target)
        assert not target.exists()
    else:
        animation.animate(_head(fall, 0.5), target, fps=10)
        assert target.stat().st_size > 1000


def test_animation_rejects_bad_arguments(fall, tmp_path):
    with pytest.raises(BipedError, match=r"\.gif"):
        animation.animate(fall, tmp_path / "fall.avi")
    with pytest.raises(BipedError, match="fps"):
        animation.animate(fall, tmp_path / "fall.gif", fps=0)
    with pytest.raises(BipedError, match="speed"):
        animation.animate(fall, tmp_path / "fall.gif", speed=float("nan"))
    with pytest.raises(BipedError, match="record='full'"):
        animation.animate(dataclasses.replace(fall, qpos=None), tmp_path / "fall.gif")


def test_render_mujoco_without_any_gl_says_which_backend_to_set(fall, tmp_path, monkeypatch):
    from biped.robot import gl

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform != "linux":
        pytest.skip("the headless check is for Linux")
    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.setattr(gl, "_failure", None)
    monkeypatch.setattr(gl, "probe", lambda name, **_: f"no {name} here")  # a machine without EGL and OSMesa
    with pytest.raises(BipedError, match="egl: no egl here; osmesa: no osmesa here.*MUJOCO_GL=egl.*libosmesa6"):
        animation.render_mujoco(fall, tmp_path / "fall.gif")
    assert not (tmp_path / "fall.gif").exists()


@pytest.mark.slow
def test_render_mujoco_with_egl_renders_or_fails_clearly(fall, tmp_path):
    """Optional: MuJoCo's own renderer, in a child process started with MUJOCO_GL=egl."""
    source = tmp_path / "short.npz"
    _head(fall, 0.2).save(source)
    target = tmp_path / "mujoco.gif"
    script = textwrap.dedent(f"""
        from biped.errors import BipedError
        from biped.sim.trajectory import Trajectory
        from biped.viz.animation import render_mujoco
        try:
            render_mujoco(Trajectory.load({str(source)!r}), {str(target)!r}, fps=10, width=160, height=90)
        except BipedError as error:
            print("BipedError:", error)
    """)
    env = {**os.environ, "MUJOCO_GL": "egl"}
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=60)
    if result.returncode != 0:
        pytest.skip(f"mujoco cannot start with MUJOCO_GL=egl here: {result.stderr.strip().splitlines()[-1:]}")
    if "BipedError" in result.stdout:
        assert "MUJOCO_GL" in result.stdout
        return
    assert _gif_frames(target) == 3
