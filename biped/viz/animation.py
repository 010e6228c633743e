"""Animations of a walk: a stick-figure GIF/MP4 and an optional MuJoCo rendering.

:func:`animate` draws the stick figure of :mod:`biped.viz.stick` with a
camera that follows the robot, the time, the step count and each leg's FSM
mode as text.  It is fast because nothing is redrawn that does not move: the
background (sky and ground band) is drawn once, and every frame restores it
and draws only the moving artists (robot, ground marks) into the Agg buffer
("blitting"); Pillow then writes the text onto the frame.  The 3 ms control ticks are sampled at the video's frame
rate, so a 5.5 s walk at 25 fps is 138 frames.

:func:`render_mujoco` renders the MuJoCo model itself offscreen, through
:class:`biped.robot.gl.Renderer`: an OpenGL context without a display, EGL
(a GPU driver or Mesa, Debian ``libegl1``) or OSMesa (Debian
``libosmesa6``), found by itself when ``MUJOCO_GL`` is unset.

Both write ``.gif`` with Pillow, or ``.mp4`` through ``ffmpeg`` (the
PATH's, or the binary of the ``imageio-ffmpeg`` package, a dependency).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Iterable, Iterator

import matplotlib
import mujoco
import numpy as np
from matplotlib import font_manager
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image, ImageDraw, ImageFont

from biped.control.fsm import LegMode
from biped.errors import BipedError, check_finite_number
from biped.robot import gl
from biped.robot.mjcf import SIDES, build_model
from biped.robot.mujoco_messages import collect_warnings
from biped.robot.spec import RobotSpec
from biped.sim.terrain import profile, terrain_of
from biped.sim.trajectory import Trajectory
from biped.viz.stick import (
    GROUND_COLOR,
    LEG_COLORS,
    StickFigure,
    checked_qpos,
    nearest_ticks,
    pose_at,
    stick_points,
)

#: Video formats, by file suffix.
FORMATS = (".gif", ".mp4")
_MODE_TEXT = {
    LegMode.SWING: "swing",
    LegMode.PUSH_OFF: "push-off",
    LegMode.LANDING: "landing",
    LegMode.BALANCE: "balance",
    LegMode.RELEASED: "released",
    LegMode.FALLEN: "fallen",
}
_FALL_COLOR = "#b2182b"
_CAMERA_SMOOTHING = 0.4  # s, width of the moving average the camera follows the hip with
_VIEW_BOTTOM = -0.12  # m, lowest z in view
_TICK_SPACING = 0.1  # m, ground marks that show the camera moving
_LABEL_SPACING = 0.5  # m, ground marks with a distance label
#: The most frames a GIF may have.  Pillow holds every frame in memory until
#: it writes the file (a 20 s walk's 501 frames at 640 x 360 took about
#: 300 MB and 5.6 s), so 60 s of walk at 25 fps is about 1 GB.
#: An MP4 streams its frames through ffmpeg and has no such limit.
MAX_GIF_FRAMES = 1501  # 60 s at 25 fps, the end frame included


def check_gif_length(seconds: float, *, fps: float = 25, speed: float = 1.0, what: str = "the GIF") -> None:
    """Raises BipedError if a GIF of ``seconds`` of trajectory would exceed MAX_GIF_FRAMES.

    Args:
      seconds: the span of the trajectory animated, s.
      fps, speed: as for :func:`animate`.
      what: how the user knows the file, for the message.
    """
    frames = len(frame_times(0.0, seconds, fps=fps, speed=speed))
    if frames > MAX_GIF_FRAMES:
        longest = (MAX_GIF_FRAMES - 1) * speed / fps
        raise BipedError(
            f"{what} of {seconds:g} s would be {frames} frames, more than the {MAX_GIF_FRAMES} a GIF may "
            f"hold in memory ({longest:g} s at {fps:g} fps); animate at most {longest:g} s, or write an .mp4"
        )


def frame_times(t_start: float, t_end: float, *, fps: float = 25, speed: float = 1.0) -> np.ndarray:
    """The trajectory times shown by a video's frames.

    Frames are evenly spaced from ``t_start`` to ``t_end`` inclusive, about
    ``speed / fps`` s of trajectory apart: ``round((t_end - t_start) * fps /
    speed) + 1`` of them, so the last frame is the trajectory's end (a fall
    is seen).

    Args:
      t_start, t_end: the trajectory's first and last time in s.
      fps: frames per second of the video.
      speed: trajectory seconds per video second (2 plays twice as fast).

    Returns:
      (K,) s, increasing.

    Raises:
      BipedError: if fps or speed is not a positive number.
    """
    fps = _positive(fps, "fps")
    speed = _positive(speed, "speed")
    span = max(float(t_end) - float(t_start), 0.0)
    n = int(round(span * fps / speed)) + 1
    return np.linspace(float(t_start), float(t_end), n) if n > 1 else np.array([float(t_end)])


def _positive(value, name: str) -> float:
    value = check_finite_number(value, name)
    if value <= 0:
        raise BipedError(f"{name} must be > 0, got {value}")
    return value


def _hold(value) -> float:
    value = check_finite_number(value, "hold_last")
    if value < 0:
        raise BipedError(f"hold_last must be >= 0 s, got {value}")
    return value


def _check_path(path: str | Path) -> Path:
    """Returns ``path`` if its format can be written here, or raises BipedError (before any rendering)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise BipedError(f"cannot write a video as {path.name!r}: use a .gif (or .mp4 with ffmpeg installed)")
    if suffix == ".mp4" and _ffmpeg() is None:
        raise BipedError(
            f"writing {path.name!r} needs ffmpeg on the PATH, which was not found; "
            "write a .gif instead (or install ffmpeg, e.g. apt-get install ffmpeg)"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _ffmpeg() -> str | None:
    """The ffmpeg to write MP4 with: matplotlib's setting or the PATH's, else imageio-ffmpeg's own binary."""
    found = shutil.which(matplotlib.rcParams["animation.ffmpeg_path"]) or shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:  # its binary is missing for this platform
        return None


def _camera_x(traj_time: np.ndarray, hip_x: np.ndarray) -> np.ndarray:
    """The hip's x smoothed over :data:`_CAMERA_SMOOTHING` s, so the camera glides."""
    if len(hip_x) < 3:
        return hip_x.copy()
    tick = float(np.median(np.diff(traj_time)))
    half = max(1, int(round(_CAMERA_SMOOTHING / tick / 2)))
    padded = np.pad(hip_x, half, mode="edge")
    return np.convolve(padded, np.ones(2 * half + 1) / (2 * half + 1), mode="valid")


def _steps_so_far(support: np.ndarray) -> np.ndarray:
    """(N,) int, support exchanges up to and including each tick."""
    return np.concatenate([[0], np.cumsum(np.diff(np.asarray(support)) != 0)])


def _write_video(
    frames: Iterable[np.ndarray], path: Path, *, fps: float, hold_last: float, size: tuple[int, int]
) -> int:
    """Writes frames to ``path`` as GIF or MP4 (from its suffix).

    Args:
      frames: (height, width, 3) uint8 RGB images.
      path: the output file, ``.gif`` or ``.mp4``.
      fps: frames per second.
      hold_last: s the last frame stays on screen.
      size: (width, height) in px of every frame.

    Returns:
      how many frames were written (the held copies not counted).
    """
    if path.suffix.lower() == ".mp4":
        return _write_mp4(frames, path, fps=fps, hold_last=hold_last, size=size)
    images: list[Image.Image] = []
    palette = None
    for frame in frames:
        image = Image.fromarray(frame, "RGB")
        if palette is None:
            # One palette from the first frame (it holds every colour but the fall's red)
            # keeps the frames' colours steady and quantizing cheap.
            palette = image.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        images.append(image.quantize(palette=palette, dither=Image.Dither.NONE))
    if not images:
        raise BipedError("no frames to write")
    frame_ms = 1000.0 / fps
    durations = [frame_ms] * len(images)
    durations[-1] += 1000.0 * hold_last
    from biped.outputs import atomic_open

    with atomic_open(path, "wb") as stream:
        images[0].save(stream, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0,
                       optimize=False, disposal=1)
    return len(images)


def _write_mp4(
    frames: Iterable[np.ndarray], path: Path, *, fps: float, hold_last: float, size: tuple[int, int]
) -> int:
    width, height = size
    # ffmpeg writes to its stdout, the safe writer's temporary file (biped.outputs): it never opens
    # a path itself, so a link planted at the target is refused, not followed.  A pipe cannot seek
    # back to write the index first, so the MP4 is fragmented (it plays everywhere all the same).
    command = [
        _ffmpeg(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
        "-r", f"{fps}", "-i", "-", "-an", "-pix_fmt", "yuv420p",
        "-movflags", "frag_keyframe+empty_moov+default_base_moof", "-f", "mp4", "pipe:1",
    ]
    from biped.outputs import atomic_open

    count = 0
    with atomic_open(path, "wb") as stream:
        process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=stream, stderr=subprocess.PIPE)
        last = None
        try:
            for frame in frames:
                process.stdin.write(np.ascontiguousarray(frame).tobytes())
                last = frame
                count += 1
            for _ in range(int(round(hold_last * fps)) if last is not None else 0):
                process.stdin.write(np.ascontiguousarray(last).tobytes())
            process.stdin.close()
        except BrokenPipeError:
            pass
        except BaseException:  # a failed render: stop ffmpeg, keep no half video
            process.kill()
            process.wait()
            raise
        error = process.stderr.read().decode(errors="replace").strip()
        if process.wait() != 0 or count == 0:
            reason = error.splitlines()[-1] if error else "no frames" if count == 0 else "no message"
            raise BipedError(f"ffmpeg could not write {path.name!r}: {reason}")
    return count


def _even(pixels: int, name: str) -> int:
    """Rounds a pixel size up to even (the MP4 encoder's yuv420p needs it)."""
    if isinstance(pixels, bool) or not isinstance(pixels, (int, np.integer)) or pixels < 16:
        raise BipedError(f"{name} must be an integer number of pixels >= 16, got {pixels!r}")
    return int(pixels) + int(pixels) % 2


def animate(
    traj: Trajectory,
    path: str | Path,
    *,
    spec: RobotSpec | None = None,
    fps: float = 25,
    speed: float = 1.0,
    width: int = 640,
    height: int = 360,
    view_width: float = 1.8,
    title: str | None = None,
    hold_last: float = 1.0,
) -> Path:
    """Writes a stick-figure video of ``traj`` with a camera that follows the robot.

    Each frame shows the robot (right leg red, left leg blue, the support foot
    filled and marked), the ground with a mark every 0.1 m and a label every
    0.5 m, and as text the time, the steps so far and each leg's FSM mode
    (:class:`biped.control.fsm.LegMode`).  A fall's last frame says so.

    Args:
      traj: a trajectory recorded with ``record="full"``.
      path: ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg); its folder is
        created if needed.
      spec: the robot it was simulated with (default ``RobotSpec()``).
      fps: video frames per second; the frames are :func:`frame_times`.
      speed: trajectory seconds per video second (0.5 is slow motion).
      width, height: video size in px.
      view_width: the width of the view in m of the walking plane.
      title: a line of text at the top right (default none).
      hold_last: s the last frame stays on screen (GIF: its duration; MP4:
        repeated frames, not counted in the frame count).

    Returns:
      the path written.

    Raises:
      BipedError: for an unknown suffix, ``.mp4`` without ffmpeg, a
        trajectory without ``qpos``, or a GIF of more than
        :data:`MAX_GIF_FRAMES` frames.
    """
    path = _check_path(path)
    width, height = _even(width, "width"), _even(height, "height")
    view_width = _positive(view_width, "view_width")
    hold_last = _hold(hold_last)
    times = np.asarray(traj.time, dtype=float)
    frame_t = frame_times(times[0], times[-1], fps=fps, speed=speed)
    if path.suffix.lower() == ".gif":
        check_gif_length(times[-1] - times[0], fps=fps, speed=speed, what=f"{path.name}")
    points = stick_points(traj, spec)
    index = nearest_ticks(times, frame_t)
    camera = _camera_x(times, points["hip"][:, 0])[index]
    frames = _stick_frames(traj, points, index, camera, width=width, height=height, view_width=view_width,
                           title=title, speed=float(speed))
    _write_video(frames, path, fps=float(fps), hold_last=hold_last, size=(width, height))
    return path


def _font(family: str, size_px: int) -> ImageFont.FreeTypeFont:
    """One of matplotlib's bundled TrueType fonts, for Pillow."""
    return ImageFont.truetype(font_manager.findfont(font_manager.FontProperties(family=family)), size_px)


def _rgb(color: str) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in to_rgb(color))


def _stick_frames(
    traj: Trajectory,
    points: dict[str, np.ndarray],
    index: np.ndarray,
    camera: np.ndarray,
    *,
    width: int,
    height: int,
    view_width: float,
    title: str | None,
    speed: float,
) -> Iterator[np.ndarray]:
    """Yields one (height, width, 3) uint8 frame per tick of ``index``.

    matplotlib blits the moving lines onto a background drawn once; Pillow
    then writes the text, which is ten times cheaper than matplotlib's text
    drawing and would otherwise take most of the time.
    """
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    view_height = view_width * height / width
    ax.set_xlim(-view_width / 2, view_width / 2)
    ax.set_ylim(_VIEW_BOTTOM, _VIEW_BOTTOM + view_height)
    ax.set_axis_off()
    terrain = terrain_of(traj.info)
    ground: list = []
    if terrain is None:  # The static background: the ground line and the band under it.
        ax.axhline(0.0, color=GROUND_COLOR, lw=1.5, zorder=1)
        ax.axhspan(_VIEW_BOTTOM - 1.0, 0.0, facecolor="#ece7dc", edgecolor="none", zorder=0.5)
    else:  # uneven ground moves with the camera: drawn every frame, its steps and rough pieces
        band = Polygon(np.zeros((3, 2)), closed=True, facecolor="#ece7dc", edgecolor="none", zorder=0.5, animated=True)
        ax.add_patch(band)
        (outline,) = ax.plot([], [], color=GROUND_COLOR, lw=1.5, zorder=1, animated=True)
        ground = [band, outline]
    (ticks,) = ax.plot([], [], "|", color=GROUND_COLOR, ms=6, mew=1.0, zorder=1.1, animated=True)
    (major,) = ax.plot([], [], "|", color=GROUND_COLOR, ms=12, mew=1.5, zorder=1.1, animated=True)
    figure = StickFigure(ax, linewidth=3.0, joint_size=5.0, animated=True)
    animated = [*ground, ticks, major, *figure.artists]
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    px_per_m = width / view_width
    ground_px = height - (0.0 - _VIEW_BOTTOM) * px_per_m
    mono, small, big = _font("DejaVu Sans Mono", 15), _font("DejaVu Sans", 11), _font("DejaVu Sans", 20)
    line = 19  # px between text lines
    ink, grey, fall_ink = _rgb("#222222"), _rgb(GROUND_COLOR), _rgb(_FALL_COLOR)
    leg_ink = {side: _rgb(LEG_COLORS[side]) for side in SIDES}
    steps = _steps_so_far(traj.support) if traj.support is not None else np.zeros(len(traj.time), int)
    speed_note = "" if speed == 1.0 else f"  (x{speed:g})"
    reason = traj.summary.get("fall_reason") or "fell"

    for i, cam in zip(index, camera):
        canvas.restore_region(background)
        lo, hi = cam - view_width / 2, cam + view_width / 2
        marks = np.arange(np.floor(lo / _TICK_SPACING), np.ceil(hi / _TICK_SPACING) + 1) * _TICK_SPACING
        labelled = np.arange(np.floor(lo / _LABEL_SPACING), np.ceil(hi / _LABEL_SPACING) + 1) * _LABEL_SPACING
        if terrain is None:
            ticks.set_data(marks - cam, np.zeros_like(marks))
            major.set_data(labelled - cam, np.zeros_like(labelled))
        else:
            xs, zs = profile(terrain, lo - 0.05, hi + 0.05)
            ground[1].set_data(xs - cam, zs)
            bottom = _VIEW_BOTTOM - 1.0
            ground[0].set_xy(np.vstack([np.column_stack([xs - cam, zs]), [[xs[-1] - cam, bottom], [xs[0] - cam, bottom]]]))
            ticks.set_data(marks - cam, terrain.height(marks))
            major.set_data(labelled - cam, terrain.height(labelled))
        support = int(traj.support[i]) if traj.support is not None else None
        figure.set_pose(pose_at(points, i), support=support, shift_x=cam, terrain=terrain)
        for artist in animated:
            ax.draw_artist(artist)

        image = Image.fromarray(np.asarray(canvas.buffer_rgba())[:, :, :3])
        draw = ImageDraw.Draw(image)
        for x in labelled:
            draw.text(((x - lo) * px_per_m, ground_px + 9), f"{x:g} m", font=small, fill=grey, anchor="mt")
        draw.text((12, 8), f"t = {traj.time[i]:5.2f} s{speed_note}", font=mono, fill=ink)
        draw.text((12, 8 + line), f"steps {steps[i]}", font=mono, fill=ink)
        fallen = False
        if traj.leg_mode is not None:
            for k, side in enumerate(SIDES):
                mode = LegMode(int(traj.leg_mode[i, k]))
                fallen = fallen or mode == LegMode.FALLEN
                role = " (support)" if support == k and not fallen else ""
                draw.text((12, 8 + (k + 2.5) * line), f"{side:5s} {_MODE_TEXT[mode]}{role}", font=mono,
                          fill=leg_ink[side])
        draw.text((width - 12, 8), f"x = {points['hip'][i, 0]:.2f} m", font=mono, fill=ink, anchor="ra")
        if title:
            draw.text((width - 12, 8 + line), title, font=small, fill=grey, anchor="ra")
        if fallen:
            draw.text((width - 12, 8 + 2.5 * line), f"FALLEN ({reason})", font=big, fill=fall_ink, anchor="ra")
        yield np.asarray(image)


def render_mujoco(
    traj: Trajectory,
    path: str | Path,
    *,
    spec: RobotSpec | None = None,
    fps: float = 25,
    speed: float = 1.0,
    width: int = 640,
    height: int = 360,
    distance: float = 2.2,
    hold_last: float = 1.0,
) -> Path:
    """Renders ``traj`` with MuJoCo's own offscreen renderer, side view, camera following.

    Optional: it needs an offscreen OpenGL backend (:mod:`biped.robot.gl`
    picks EGL or OSMesa when ``MUJOCO_GL`` is unset).

    Args:
      traj: a trajectory recorded with ``record="full"``.
      path: ``.gif`` or ``.mp4`` (needs ffmpeg).
      spec: the robot it was simulated with (default ``RobotSpec()``).
      fps, speed: as :func:`animate`.
      width, height: image size in px.
      distance: camera distance from the robot in m.
      hold_last: s the last frame stays on screen.

    Returns:
      the path written.

    Raises:
      BipedError: if no OpenGL context can be created (the message names the
        environment variable and the Debian package), for an unknown suffix,
        or ``.mp4`` without ffmpeg.
    """
    path = _check_path(path)
    width, height = _even(width, "width"), _even(height, "height")
    qpos = checked_qpos(traj)
    terrain = terrain_of(traj.info)
    model = build_model(spec, None if terrain is None else terrain.segments())  # the ground it was walked on
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    renderer = gl.Renderer(model, height=height, width=width)  # one BipedError where no OpenGL works
    times = np.asarray(traj.time, dtype=float)
    index = nearest_ticks(times, frame_times(times[0], times[-1], fps=fps, speed=speed))
    camera_x = _camera_x(times, qpos[:, 0])[index]
    steps = _steps_so_far(traj.support) if traj.support is not None else np.zeros(len(times), int)

    font = _font("DejaVu Sans Mono", 15)

    def frames() -> Iterator[np.ndarray]:
        data = mujoco.MjData(model)
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.distance = distance
        camera.azimuth = 90.0  # looking along +y: x to the right, the right leg in front
        camera.elevation = -8.0
        with renderer:
            for i, cam in zip(index, camera_x):
                data.qpos[:] = qpos[i]
                with collect_warnings():  # a diverged pose must not print (or log) MuJoCo's warning
                    mujoco.mj_forward(model, data)
                camera.lookat[:] = (cam, 0.0, 0.38)
                renderer.update_scene(data, camera)
                _add_ground_marks(renderer.scene, cam, distance)
                image = Image.fromarray(renderer.render())
                ImageDraw.Draw(image).text((12, 8), f"t = {times[i]:5.2f} s   steps {steps[i]}", font=font,
                                           fill=(240, 240, 240))
                yield np.asarray(image)

    _write_video(frames(), path, fps=float(fps), hold_last=_hold(hold_last),
                 size=(width, height))
    return path


def _add_ground_marks(scene: mujoco.MjvScene, centre_x: float, half_span: float) -> None:
    """Adds thin dark strips across the floor every 0.1 m, so the moving camera shows motion."""
    rgba = np.array([0.35, 0.3, 0.25, 1.0], dtype=np.float32)
    for x in np.arange(np.floor((centre_x - half_span) / _TICK_SPACING),
                       np.ceil((centre_x + half_span) / _TICK_SPACING) + 1) * _TICK_SPACING:
        if scene.ngeom >= scene.maxgeom:
            return
        major = abs(x / _LABEL_SPACING - round(x / _LABEL_SPACING)) < 1e-6
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=np.array([0.006 if major else 0.003, 0.3, 0.0005]),
            pos=np.array([x, 0.0, 0.0005]),
            mat=np.eye(3).ravel(),
            rgba=rgba,
        )
        scene.ngeom += 1
