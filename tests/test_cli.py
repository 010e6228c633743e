"""The command line end to end.  The first and the help test run ``python -m biped`` in a subprocess (the
real entry point and exit code); the others run :func:`biped.cli.main` in this process (``run_main``: the
same streams, exit code and warnings, without a process start each)."""

import json

import mujoco
import pytest

from _cli import assert_one_line_error, run_cli, run_main
from _images import LEG_RGB, assert_drawn, colour_mask, gif_frames, leg_columns, png_pixels
from biped.sim.trajectory import SUMMARY_KEYS

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end


def test_walk_json_reports_p0_steps_and_fall_time():
    proc = run_cli("walk", "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary["fell"] and summary["steps"] >= 3 and summary["balance_time_s"] < 5.5


def test_walk_readable_summary(capfd):
    proc = run_main(capfd, "walk", "--gains", "walker", "--duration", "2")
    assert proc.returncode == 0, proc.stderr
    assert "walked the whole episode" in proc.stdout and "steps" in proc.stdout


def test_model_mjcf_loads_and_json_is_the_spec(capfd):
    proc = run_main(capfd, "model", "--mjcf")
    assert proc.returncode == 0
    model = mujoco.MjModel.from_xml_string(proc.stdout)
    assert model.body("torso").mass[0] == pytest.approx(5.0)
    spec = json.loads(run_main(capfd, "model", "--json").stdout)
    assert spec["shank_inertia"] == pytest.approx(34.286e-3)


def test_python_m_biped_and_help():
    proc = run_cli("--help")
    assert proc.returncode == 0 and "walk" in proc.stdout


def _p0_with_kp1(raw_value: str) -> str:
    """p0's gains as JSON text with kp1's value replaced by ``raw_value`` verbatim."""
    from biped.control.gains import load_gains

    values = load_gains("p0").to_dict()
    values["kp1"] = "__X__"
    return json.dumps(values).replace('"__X__"', raw_value)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ('{"kp1": 1, "bogus": 2}', "unknown gain 'bogus'"),
        (_p0_with_kp1("NaN"), "gain kp1 in"),
        (_p0_with_kp1('"fast"'), "must be a number"),
        ("not json", "not valid JSON"),
    ],
)
def test_bad_gains_file_is_one_line_exit_2(tmp_path, text, fragment, capfd):
    path = tmp_path / "g.json"
    path.write_text(text)
    assert_one_line_error(run_main(capfd, "walk", "--gains", path), fragment)


def test_missing_gains_file(tmp_path, capfd):
    assert_one_line_error(run_main(capfd, "walk", "--gains", tmp_path / "none.json"), "no such file")


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["walk", "--duration", "abc"], "invalid number 'abc'"),
        (["walk", "--duration", "-2"], "duration must be > 0"),
        (["walk", "--push", "1"], "--push T,IMPULSE needs 2"),
        (["walk", "--slope", "nan"], "must be finite"),
        (["walk", "--config", "missing.toml"], "does not exist"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_options_are_one_line_exit_2(args, fragment, capfd):
    assert_one_line_error(run_main(capfd, *args), fragment)


def test_bad_config_keys(tmp_path, capfd):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[robot]\nknee_dampin = 1.0\n")
    assert_one_line_error(run_main(capfd, "walk", "--config", cfg), "unknown robot parameter 'knee_dampin'")
    cfg.write_text("[robot]\nknee_damping = 'soft'\n")
    assert_one_line_error(run_main(capfd, "walk", "--config", cfg), "knee_damping must be a number")
    cfg.write_text("[robots]\nknee_damping = 1\n")
    assert_one_line_error(run_main(capfd, "walk", "--config", cfg), "unknown table [robots]")
    cfg.write_text("[robot\n")
    assert_one_line_error(run_main(capfd, "walk", "--config", cfg), "not valid TOML")


def test_config_changes_the_robot(tmp_path, capfd):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[robot]\ninertia = 'geometric'\n[episode]\nduration = 1.0\n")
    proc = run_main(capfd, "walk", "--config", cfg, "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["duration_s"] == 1.0


def test_walk_out_writes_trajectory_summary_filmstrip_and_animation(tmp_path, capfd):
    from biped.sim.trajectory import Trajectory

    proc = run_main(capfd, "walk", "--gains", "walker", "--duration", "1.5", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] >= 1 and not summary["fell"]
    traj = Trajectory.load(tmp_path / "trajectory.npz")
    assert traj.summary == summary
    strip = png_pixels(tmp_path / "filmstrip.png")
    assert strip.shape[1] > 500
    assert_drawn(strip)
    assert leg_columns(strip, "right").size > 50 and leg_columns(strip, "left").size > 50  # the robot is drawn
    frames = gif_frames(tmp_path / "walk.gif")
    assert len(frames) == round((traj.time[-1] - traj.time[0]) * 25) + 1  # 25 frames per second of walk, the end too
    assert all(f.shape == (360, 640, 3) for f in frames)
    assert (frames[0] != frames[-1]).any(axis=-1).mean() > 0.001  # the robot moved
    for frame in (frames[0], frames[-1]):  # both legs, in their colours, on the first and the last frame
        assert colour_mask(frame, LEG_RGB["right"], tolerance=50).sum() > 20
        assert colour_mask(frame, LEG_RGB["left"], tolerance=50).sum() > 20


def test_the_package_api():
    import biped

    traj = biped.simulate(biped.load_gains("p0"), duration=1.0)
    assert isinstance(biped.fitness(traj), biped.Fitness)
    assert biped.Gains.from_vector(biped.load_gains("p0").to_vector()) == biped.load_gains("p0")
