"""``inputs.json``: what ``biped walk``, ``analyze`` and ``robustness`` write beside their results with ``--out``
(the command, the gains and every setting walked), and that it walks the same walk again as a gain file."""

import html
import json

import mujoco
import pytest

from _cli import assert_one_line_error, run_main
from biped.control.gains import load_gain_set, load_gains
from biped.experiments.artifacts import INPUTS_NAME, inputs_document
from biped.outputs import biped_version
from biped.sim.config import SimConfig

pytestmark = pytest.mark.slow  # the CLI end to end

CONFIG = """[robot]
knee_damping = 0.25
[controller]
cop_margin = 0.8
[initial]
speed = 0.55
"""


def test_a_walks_inputs_walk_it_again_bit_for_bit_as_a_gain_file(tmp_path, capfd):
    config = tmp_path / "c.toml"
    config.write_text(CONFIG)
    args = ("walk", "--gains", "robust", "--config", str(config), "--duration", "2.5", "--speed", "0.6@0,0.7@1.5",
            "--no-animation")  # fmt: skip
    proc = run_main(capfd, *args, "--out", tmp_path / "w")
    assert proc.returncode == 0, proc.stderr
    inputs = json.loads((tmp_path / "w" / INPUTS_NAME).read_text())
    assert inputs["command"] == "biped " + " ".join([*args, "--out", str(tmp_path / "w")])
    assert inputs["gains_source"] == "robust" and inputs["gains"] == load_gains("robust").to_dict()
    assert inputs["robot"]["knee_damping"] == 0.25 and inputs["controller"]["cop_margin"] == 0.8  # the config's
    assert inputs["initial"]["speed"] == 0.55
    assert inputs["controller"]["loading_ankle"] == "stance-rate"  # robust's own settings under the config's
    assert inputs["episode"]["duration"] == 2.5  # the command's option over the config
    assert inputs["biped_version"] == biped_version() and inputs["mujoco_version"] == mujoco.__version__
    # As a gain file, with no config and no --speed: the same robot, controller (the speed command in it) and start.
    again = SimConfig.for_gains(tmp_path / "w" / INPUTS_NAME)
    walked = SimConfig.for_gains("robust", {"robot": {"knee_damping": 0.25}, "controller": {"cop_margin": 0.8},
                                            "initial": {"speed": 0.55}})  # fmt: skip
    walked_with_speed = SimConfig.for_gains("robust", {"controller": {"cop_margin": 0.8, "speed": "0.6@0,0.7@1.5"}})
    assert again.robot == walked.robot and again.initial == walked.initial
    assert again.controller == walked_with_speed.controller  # the speed command in it
    proc = run_main(capfd, "walk", "--gains", tmp_path / "w" / INPUTS_NAME, "--duration", "2.5", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == json.loads((tmp_path / "w" / "summary.json").read_text())


def test_the_terrain_and_the_episode_are_recorded_and_a_flat_walk_has_no_terrain(tmp_path, capfd):
    proc = run_main(capfd, "walk", "--gains", "walker", "--duration", "1", "--slope", "1.5", "--rough", "0.004,3",
                    "--no-animation", "--out", tmp_path / "rough")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    inputs = json.loads((tmp_path / "rough" / INPUTS_NAME).read_text())
    assert inputs["episode"]["slope_deg"] == 1.5 and inputs["terrain"]["rough_height"] == 0.004
    assert inputs["terrain"]["rough_seed"] == 3
    doc = inputs_document(command="biped walk", gains=load_gains("walker"), gains_source="walker",
                          sim=SimConfig.for_gains("walker"))  # fmt: skip
    assert "terrain" not in doc and doc["gains"] == load_gain_set("walker").gains.to_dict()


def test_robustness_and_analyze_write_their_inputs_and_a_failed_walk_keeps_them(tmp_path, capfd, nan_torque_gains):
    none = [arg for axis in ("push-impulses", "slopes", "start-speeds", "mass-changes", "torso-mass-changes", "frictions",
                             "motor-strength-changes", "floor-steps", "rough-heights", "commanded-speeds")
            for arg in (f"--{axis}", "none")]  # fmt: skip
    proc = run_main(capfd, "robustness", "--gains", "walker", "--duration", "1", "--executor", "serial", *none[2:],
                    "--push-impulses", "1", "--out", tmp_path / "r")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    inputs = json.loads((tmp_path / "r" / INPUTS_NAME).read_text())
    assert inputs["gains_source"] == "walker" and inputs["command"].startswith("biped robustness --gains walker")
    assert inputs["episode"]["duration"] == SimConfig.for_gains("walker").episode.duration  # the grid's walks: its own
    page = (tmp_path / "r" / "report.html").read_text()
    assert f"Made by <code>{html.escape(inputs['command'])}</code>" in page  # the report names the command
    proc = run_main(capfd, "analyze", "--gains", "walker", "--duration", "3", "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    inputs = json.loads((tmp_path / "a" / INPUTS_NAME).read_text())
    assert inputs["gains"] == load_gains("walker").to_dict()
    assert run_main(capfd, "report", tmp_path / "a").returncode == 0
    assert f"Made by <code>{html.escape(inputs['command'])}</code>" in (tmp_path / "a" / "report.html").read_text()
    (tmp_path / "a" / INPUTS_NAME).write_text("{not json")  # a damaged inputs.json is named, not a traceback
    assert_one_line_error(run_main(capfd, "report", tmp_path / "a"), f"{tmp_path / 'a' / INPUTS_NAME}")
    proc = run_main(capfd, "robustness", "--gains", nan_torque_gains, "--duration", "1", "--out", tmp_path / "bad", *none)
    assert proc.returncode == 2
    assert json.loads((tmp_path / "bad" / INPUTS_NAME).read_text())["gains_source"] == str(nan_torque_gains)


def test_the_sampled_referee_and_each_speed_of_speeds_write_their_inputs(tmp_path, capfd):
    none = [arg for axis in ("push-impulses", "slopes", "start-speeds", "mass-changes", "torso-mass-changes", "frictions",
                             "motor-strength-changes", "floor-steps", "rough-heights", "commanded-speeds")
            for arg in (f"--{axis}", "none")]  # fmt: skip
    proc = run_main(capfd, "robustness", "--gains", "walker", "--duration", "1", "--executor", "serial", *none,
                    "--speeds", "0.6,0.7", "--out", tmp_path / "speeds")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for speed in ("0.6", "0.7"):  # each folder's controller carries its own commanded speed
        inputs = json.loads((tmp_path / "speeds" / f"speed_{speed}" / INPUTS_NAME).read_text())
        assert inputs["controller"]["speed"] == speed and "--speeds 0.6,0.7" in inputs["command"]
    proc = run_main(capfd, "robustness", "--gains", "walker", "--duration", "1", "--executor", "serial", "--sample", "1",
                    "--out", tmp_path / "sampled")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    inputs = json.loads((tmp_path / "sampled" / INPUTS_NAME).read_text())
    assert "--sample 1" in inputs["command"] and inputs["gains"] == load_gains("walker").to_dict()
