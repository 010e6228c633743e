"""biped walk --out DIR --video: MuJoCo's offscreen rendering as walk.mp4, or one line and exit 2 without GL."""

import os
import subprocess
import sys

import numpy as np
import pytest


def _env(**changes):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    env.update(changes)
    return env


def _walk(*args, env=None):
    return subprocess.run([sys.executable, "-m", "biped", "walk", "--gains", "robust", "--duration", "0.6", "--no-animation", *args],
                          capture_output=True, text=True, env=env or _env(), timeout=600)


@pytest.mark.slow
def test_video_writes_a_rendered_mp4_headless_with_mujoco_gl_unset(tmp_path):
    from biped.errors import BipedError
    from biped.robot import gl

    try:
        gl.backend()
    except BipedError as error:
        pytest.skip(f"no offscreen OpenGL here: {error}")
    out = tmp_path / "run"
    run = _walk("--out", str(out), "--video")
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stderr == "" and f"wrote {out}/walk.mp4 (MuJoCo's rendering, " in run.stdout
    import imageio_ffmpeg

    frames = list(imageio_ffmpeg.read_frames(str(out / "walk.mp4")))
    meta, images = frames[0], [np.frombuffer(f, np.uint8) for f in frames[1:]]
    assert meta["size"] == (640, 360) and meta["fps"] == 25
    assert len(images) == round(0.6 * 25) + 1 + 25  # the frames of 0.6 s, and the last held for 1 s
    first, middle = (image.reshape(360, 640, 3) for image in (images[0], images[len(images) // 2]))
    assert first.std() > 20 and not np.array_equal(first, middle)  # a scene, and the robot moved
    assert {p.name for p in out.iterdir()} == {"trajectory.npz", "summary.json", "filmstrip.png", "walk.mp4", "inputs.json"}


def test_without_gl_it_is_one_line_and_exit_2_before_simulating(tmp_path):
    out = tmp_path / "run"
    run = _walk("--out", str(out), "--video", env=_env(MUJOCO_GL="disable"))
    assert run.returncode == 2 and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "rendering is off" in lines[0] and "MUJOCO_GL=egl" in lines[0]
    assert not out.exists()  # nothing simulated, nothing written


def test_video_needs_out(tmp_path, capfd):
    from _cli import run_main

    run = run_main(capfd, "walk", "--gains", "robust", "--duration", "0.6", "--no-animation", "--video")  # no GL needed
    assert run.returncode == 2 and run.stderr.strip() == "biped walk: error: --video writes walk.mp4 into the --out folder; give --out DIR"


@pytest.mark.slow
def test_a_planted_link_at_walk_mp4_is_refused_not_followed(tmp_path):
    from biped.errors import BipedError
    from biped.robot import gl

    try:
        gl.backend()
    except BipedError as error:
        pytest.skip(f"no offscreen OpenGL here: {error}")
    out, victim = tmp_path / "run", tmp_path / "victim.txt"
    out.mkdir()
    victim.write_text("keep me")
    (out / "walk.mp4").symlink_to(victim)
    run = _walk("--out", str(out), "--video")
    assert run.returncode == 2 and "symbolic link" in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert victim.read_text() == "keep me"
    assert (out / "summary.json").exists()  # the walk's own files are kept
