"""Hostile but realistic input to ``biped walk`` and ``biped model``, as a user types it.

Every case runs the command line and checks what the user sees: exit code 0
with honest output, or exit code 2 with one line on stderr that names the
value and the fix, never a traceback or a hang.  Cases where a regression
could hang or flood the machine (huge budgets, FIFOs, devices), or that need
the process itself (a file-size limit, a read-only mount, the environment's
warning filters, the working folder MuJoCo logs into), run the real command
in a subprocess with a timeout; the others run :func:`biped.cli.main` in this
process (``run_main``: the same streams, exit code and warnings, without a
process start each).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys

import pytest

from _cli import assert_one_line_error, run_cli, run_main
from _images import assert_drawn, leg_columns, png_pixels
from biped.control.gains import load_gains
from biped.sim.trajectory import Trajectory

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end


def _strict_json(text: str):
    """json.loads that refuses NaN and Infinity, as any other JSON reader would."""
    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


# --- divergence: finite results, kept, then one error line ---------------------------------

_TORQUES_DIVERGED = ("biped walk: error: the simulation diverged: the controller's torques are not finite at 0.000 s")


def test_walk_json_of_a_diverging_walk_is_finite_json_then_one_error_line(nan_torque_gains, capfd):
    proc = run_main(capfd, "walk", "--gains", nan_torque_gains, "--json")
    assert_one_line_error(proc, _TORQUES_DIVERGED)
    # the line names the gain beyond any the controller meant, and the fix
    assert "(the largest gain is theta_sp3 = 1e+308); give values of a sane size" in proc.stderr
    summary = _strict_json(proc.stdout)  # what was computed is still printed, as finite JSON
    assert summary["fell"] and summary["fall_reason"] == "diverged"
    assert all(math.isfinite(summary[k]) for k in ("distance_m", "balance_time_s", "energy_J", "mean_speed_mps"))


def test_walk_out_of_a_diverging_walk_writes_everything_then_fails(nan_torque_gains, tmp_path, capfd):
    out = tmp_path / "walk"
    proc = run_main(capfd, "walk", "--gains", nan_torque_gains, "--out", out, "--no-animation")
    assert_one_line_error(proc, f"{_TORQUES_DIVERGED}; what it simulated is in {out}/;")
    assert "fell at 0.000 s (diverged)" in proc.stdout
    assert _strict_json((out / "summary.json").read_text())["fall_reason"] == "diverged"
    assert (out / "trajectory.npz").stat().st_size > 0
    strip = png_pixels(out / "filmstrip.png")  # the robot where it diverged, at t = 0, in its legs' colours
    assert_drawn(strip)
    assert leg_columns(strip, "right").size > 0 and leg_columns(strip, "left").size > 0


def test_a_large_gain_that_does_not_diverge_is_not_named(capfd, tmp_path):
    """Only a divergence is an error: p0 with kp1 = 1e6 walks and falls, exit 0, no error line."""
    path = tmp_path / "stiff_gain.json"
    path.write_text(json.dumps(load_gains("p0").replace(kp1=1e6).to_dict()))
    proc = run_main(capfd, "walk", "--gains", path, "--duration", "1", "--json")
    summary = _strict_json(proc.stdout)
    assert summary["fall_reason"] != "diverged"
    assert proc.returncode == 0 and proc.stderr == ""


def test_analyze_of_a_diverging_walk_reports_then_fails(nan_torque_gains, capfd):
    proc = run_main(capfd, "analyze", "--gains", nan_torque_gains, "--duration", "1")
    assert_one_line_error(proc, "biped analyze: error: the simulation diverged: the controller's torques are not finite")
    assert "fell at 0.00 s (diverged)" in proc.stdout


def test_robustness_whose_nominal_walk_diverges_reports_then_fails(nan_torque_gains, tmp_path, capfd):
    none = [arg for axis in ("push-impulses", "slopes", "start-speeds", "mass-changes", "torso-mass-changes", "frictions",
                             "motor-strength-changes", "floor-steps", "rough-heights", "commanded-speeds")
            for arg in (f"--{axis}", "none")]  # fmt: skip
    out = tmp_path / "rob"
    proc = run_main(capfd, "robustness", "--gains", nan_torque_gains, "--duration", "1", "--out", out, *none)
    assert_one_line_error(proc, "biped robustness: error: the nominal walk's simulation diverged at 0.000 s, so the grid's "
                                f"cases say nothing of the gait; biped walk --gains {nan_torque_gains} (with the same --config)")
    assert "does not survive 1 s" in proc.stdout
    assert _strict_json((out / "robustness.json").read_text())["nominal"]["fall_reason"] == "diverged"  # kept


def test_learning_whose_best_diverges_keeps_the_run_then_fails_and_walk_names_the_robot_value(tmp_path, capfd):
    config = tmp_path / "stiff.toml"
    config.write_text("[robot]\nankle_stiffness = 1e9\n[episode]\nduration = 0.5\n[learn]\nexecutor = 'serial'\nmax_evals = 2\n")
    out = tmp_path / "run"
    proc = run_main(capfd, "learn", "--config", config, "--out", out, "--quiet", "--no-render")
    assert_one_line_error(proc, f"the best candidate's simulation diverged at 0.000 s, so the run learned no gait (it is kept "
                                f"in {out}/); biped walk --gains {out}/best.json says what diverged")
    assert json.loads((out / "best.json").read_text())["robot"]["ankle_stiffness"] == 1e9  # the run folder is whole
    proc = run_main(capfd, "walk", "--gains", out / "best.json", "--duration", "0.5")
    # best.json carries the robot it was learned on: the value named is the one that differs from the default robot
    assert_one_line_error(proc, "the [robot] values you changed (ankle_stiffness = 1000000000.0) may be beyond")


# --- unbounded resources: refused before anything is allocated or spawned ---------------


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["walk", "--duration", "1e9"], "more than the 600 s one episode may simulate; simulate a longer walk in pieces"),
        (["analyze", "--duration", "1e9"], "more than the 600 s"),
        (["walk", "--duration", "600", "--out", "{tmp}/long"], "more than the 1501 a GIF may hold"),
        (["learn", "--workers", "1000", "--out", "{tmp}/run"], "workers for the process evaluator must be at most"),
        (["robustness", "--workers", "1000"], "must be at most"),
        (["learn", "--executor", "ray", "--workers", "1000", "--out", "{tmp}/run"], "ray evaluator must be at most"),
    ],
)
def test_unbounded_requests_are_one_line_exit_2(tmp_path, args, fragment):
    args = [a.format(tmp=tmp_path) for a in args]
    assert_one_line_error(run_cli(*args, timeout=60), fragment)
    assert not (tmp_path / "long").exists() and not (tmp_path / "run").exists()  # nothing was started


@pytest.mark.parametrize(
    "table, fragment",
    [
        ("[robot]\ntimestep = 1e-7\n", "55,000,000 physics steps, more than the 6,000,000"),
        ("[controller]\ncontrol_period = 1e308\n", "control_period must be at most 0.1 s"),
        ("[episode]\nduration = 1e9\n", "episode.duration 1e+09 s is more than the 600 s"),
        ("[episode]\nduration = 1e-9\n", "shorter than one control period"),
    ],
)
def test_settings_that_cannot_finish_are_refused(tmp_path, table, fragment):
    config = tmp_path / "c.toml"
    config.write_text(table)
    assert_one_line_error(run_cli("walk", "--config", config, timeout=60), fragment)


def test_learn_refuses_them_before_it_makes_a_run_folder(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text("[robot]\ntimestep = 1e-7\n")
    assert_one_line_error(run_cli("learn", "--config", config, "--out", tmp_path / "run", timeout=60), "physics steps")
    assert not (tmp_path / "run").exists()


@pytest.fixture()
def fifo(tmp_path):
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("option, what", [("--gains", "gains file"), ("--config", "config file")])
def test_a_fifo_or_a_device_is_refused_not_read(fifo, option, what):
    # reading a FIFO waits for a writer for ever, /dev/zero never ends: both must fail at once
    assert_one_line_error(run_cli("walk", option, fifo, timeout=30), f"{what} {fifo} is a FIFO (named pipe)")
    assert_one_line_error(run_cli("walk", option, "/dev/zero", timeout=30), "is a character device")


def test_an_oversized_gains_file_is_refused(tmp_path, capfd):
    path = tmp_path / "big.json"
    gains = load_gains("p0").to_dict()
    path.write_text(json.dumps({**gains, "padding": "x" * (2 << 20)}))  # 2 MiB
    assert_one_line_error(run_main(capfd, "walk", "--gains", path), "more than the 1 MiB a gains file may have")


# --- input classes that used to end in a traceback ----------------------------------------


def _p0_text_with_kp1(raw: str) -> str:
    values = load_gains("p0").to_dict()
    values["kp1"] = "__X__"
    return json.dumps(values).replace('"__X__"', raw)


@pytest.mark.parametrize(
    "content, fragment",
    [
        (b"\xff\xfe{\x00}", "is not UTF-8 text (byte 0 is 0xff)"),
        (bytes(range(256)) * 8, "is not UTF-8 text"),  # a binary file
        (_p0_text_with_kp1("1" * 5000).encode(), "gain kp1 in"),  # more digits than Python converts
        (_p0_text_with_kp1("1e999").encode(), "must be finite"),
        (("[" * 100_000 + "]" * 100_000).encode(), "nests JSON arrays or objects too deeply"),
    ],
)
def test_hostile_gains_files_are_one_line_exit_2(tmp_path, content, fragment, capfd):
    path = tmp_path / "gains.json"
    path.write_bytes(content)
    assert_one_line_error(run_main(capfd, "walk", "--gains", path), fragment)


@pytest.mark.parametrize(
    "content, fragment",
    [
        (b"\xff\xfe[robot]\n", "is not UTF-8 text"),
        (b"a = " + b"[" * 100_000 + b"]" * 100_000, "nests TOML arrays or tables too deeply"),
        (b"[robot]\nfoot_mass = " + b"1" * 5000 + b"\n", "holds a number too long to read"),
        (b"[robot]\nfoot_mass = " + b"1" * 400 + b"\n", "RobotSpec.foot_mass must be finite"),
        (b"[controller]\ncontrol_period = 1e-300\n", "5.5e+300 control ticks"),  # an overflowing period
    ],
)
def test_hostile_config_files_are_one_line_exit_2(tmp_path, content, fragment, capfd):
    path = tmp_path / "config.toml"
    path.write_bytes(content)
    assert_one_line_error(run_main(capfd, "walk", "--config", path), fragment)


@pytest.mark.parametrize(
    "robot, fragment",
    [
        ("foot_mass = 1e-20", "RobotSpec.foot_mass = 1e-20 is the cause"),  # below MuJoCo's mjMINVAL: no compile
        ("torso_mass = 1e300", "RobotSpec.torso_mass = 1e+300 is the cause"),  # compiles to a singular inertia
    ],
)
def test_robots_mujoco_refuses_are_named(tmp_path, robot, fragment, capfd):
    path = tmp_path / "robot.toml"
    path.write_text(f"[robot]\n{robot}\n")
    proc = run_main(capfd, "walk", "--config", path)
    assert_one_line_error(proc, fragment)
    assert "MuJoCo: " in proc.stderr


def test_model_names_a_robot_mujoco_refuses_too(tmp_path, capfd):
    path = tmp_path / "robot.toml"
    path.write_text("[robot]\ntorso_inertia = 1e-30\n")
    assert_one_line_error(run_main(capfd, "model", "--config", path), "RobotSpec.torso_inertia = 1e-30 is the cause")


def test_a_mass_change_mujoco_refuses_is_named(tmp_path, capfd):
    path = tmp_path / "changes.toml"
    path.write_text("[perturbations]\nmass_changes = [-99.99999999999]\n")  # a mass scale of 1e-13
    proc = run_main(capfd, "learn", "--config", path, "--out", tmp_path / "run")
    assert_one_line_error(proc, "perturbations.mass_changes -100 makes a robot MuJoCo cannot simulate")
    assert not (tmp_path / "run").exists()


def test_walk_out_on_a_full_disk(tmp_path):
    """A file-size limit makes every write past 2000 bytes fail (EFBIG), as a full disk does (ENOSPC)."""
    import resource

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "biped", "walk", "--duration", "1", "--out", str(tmp_path / "walk")],
                          capture_output=True, text=True, env=env, timeout=300,
                          preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000)))  # fmt: skip
    assert_one_line_error(proc, "File too large")


def test_walk_out_into_a_read_only_folder(tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    walk = [sys.executable, "-m", "biped", "walk", "--duration", "1", "--out", str(out)]
    if os.geteuid() != 0:
        out.chmod(0o555)
        proc = subprocess.run(walk, capture_output=True, text=True, timeout=120)
    else:  # root writes through permissions: mount a read-only tmpfs there, in a private mount namespace
        if shutil.which("unshare") is None:
            pytest.skip("needs unshare(1) to make a read-only folder as root")
        script = f'mount -t tmpfs -o ro,size=1m tmpfs "{out}" || exit 97; exec "$@"'
        proc = subprocess.run(["unshare", "--mount", "sh", "-c", script, "sh", *walk],
                              capture_output=True, text=True, timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
        if proc.returncode == 97:
            pytest.skip(f"cannot mount a read-only tmpfs here: {proc.stderr.strip()}")
    assert_one_line_error(proc, "Read-only file system" if os.geteuid() == 0 else "Permission denied")


# --- wrong results that used to be accepted without a word --------------------------------


@pytest.mark.parametrize(
    "args, fragment",
    [
        # 1e-9 s once "walked the whole episode at 24814 m/s": one tick of 3 ms summarised as 1e-9 s
        (["walk", "--duration", "1e-9"], "shorter than one control period (0.003 s)"),
        # a push after the end was never applied
        (["walk", "--push", "6,1"], "the push at 6 s comes after the episode ends (5.499 s"),
        (["walk", "--duration", "2", "--push", "2.01,1"], "after the episode ends (2.001 s"),  # 667 ticks
        (["walk", "--push=-1,1"], "comes before the episode starts (0 s)"),
        (["learn", "--weights", "0,0,0,0", "--out", "{tmp}/run"], "are all zero"),
        # a negative weight rewarded doing worse: -1,-1,-1,-1 learned the fastest fall
        (["learn", "--weights=-1,-1,-1,-1", "--out", "{tmp}/run"], "weight w_l is -1: a weight must be >= 0"),
        (["learn", "--weights", "3,2,-0.5,1", "--out", "{tmp}/run"], "weight w_e is -0.5: a weight must be >= 0"),
        (["sweep", "--weights-list", "3,2,1,1;1,1,1,-1", "--out", "{tmp}/run"], "weight w_c is -1"),
        (["compare", "--weights", "0,-1,0,0", "--out", "{tmp}/run"], "weight w_b is -1"),
    ],
)
def test_meaningless_requests_are_refused(tmp_path, args, fragment, capfd):
    args = [a.format(tmp=tmp_path) for a in args]
    assert_one_line_error(run_main(capfd, *args), fragment)
    assert not (tmp_path / "run").exists()


def test_the_shortest_walk_is_one_tick_and_honest(capfd):
    proc = run_main(capfd, "walk", "--duration", "0.003", "--json")
    assert proc.returncode == 0, proc.stderr
    summary = _strict_json(proc.stdout)
    assert summary["balance_time_s"] == 0.003 and summary["duration_s"] == 0.003
    assert abs(summary["mean_speed_mps"]) < 1.0  # a robot standing still, not 24814 m/s


# --- MuJoCo's noise ----------------------------------------------------------------------------


def test_a_diverging_walk_leaves_no_mujoco_log_and_a_quiet_stderr(tmp_path):
    """MuJoCo warns (QACC) on an ankle spring too stiff to integrate; the warning belongs in the trajectory."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    (cwd / "stiff.toml").write_text("[robot]\nankle_stiffness = 1e9\n")
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONWARNINGS="error::RuntimeWarning")  # numpy's warnings fail
    for extra in (["--json"], ["--out", "walk"]):
        proc = subprocess.run([sys.executable, "-m", "biped", "walk", "--config", "stiff.toml", "--duration", "1", *extra],
                              cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
        # the one error line names the robot value the config changed, and the fix; MuJoCo's own warning stays out
        assert_one_line_error(proc, "the simulation diverged: MuJoCo reset an unstable state during the tick from 0.000 s")
        assert ("the [robot] values you changed (ankle_stiffness = 1000000000.0) may be beyond what MuJoCo integrates "
                "at the 0.001 s step; check them, or take a smaller [robot] timestep") in proc.stderr
    traj = Trajectory.load(cwd / "walk" / "trajectory.npz")
    assert traj.summary["fall_reason"] == "diverged"
    assert any("The simulation is unstable" in w for w in traj.info["mujoco_warnings"])
    assert traj.info["divergence_kind"] == "mujoco"
    # MuJoCo warns while compiling a robot this heavy ("Inertia matrix is too close to singular"):
    # the warning becomes the one error line, not a print and a log file
    (cwd / "heavy.toml").write_text("[robot]\ntorso_mass = 1e300\n")
    proc = subprocess.run([sys.executable, "-m", "biped", "walk", "--config", "heavy.toml"],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert_one_line_error(proc, "Inertia matrix is too close to singular")
    assert proc.stdout == ""
    assert sorted(p.name for p in cwd.iterdir()) == ["heavy.toml", "stiff.toml", "walk"]  # no MUJOCO_LOG.TXT
