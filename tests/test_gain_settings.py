"""A gain set's settings go under a config's keys in one rule, in Python as on the command line."""

import json

import pytest

from _cli import run_main
from biped import load_gains, simulate
from biped.control.gains import load_gain_set, named_sets, settings_under
from biped.experiments.cycle import analyze
from biped.experiments.robustness import Grid, robustness
from biped.sim.axes import AXES
from biped.sim.config import SimConfig

WITH_SETTINGS = [name for name in named_sets() if load_gain_set(name).settings]
_OFF = {a.key: () for a in AXES.values() if a.refereed}


def test_some_shipped_sets_carry_settings():
    assert "robust" in WITH_SETTINGS and "p0" not in WITH_SETTINGS


@pytest.mark.slow
@pytest.mark.parametrize("name", WITH_SETTINGS)
def test_load_gains_keeps_the_settings_and_simulate_walks_with_them(name, capfd):
    gains = load_gains(name)
    assert gains.settings == load_gain_set(name).settings
    assert gains == load_gain_set(name).gains and gains.replace(kp1=gains.kp1).settings == gains.settings
    proc = run_main(capfd, "walk", "--gains", name, "--duration", "3", "--json")
    assert proc.returncode == 0, proc.stderr
    cli = json.loads(proc.stdout)
    api = simulate(gains, duration=3.0).summary
    for key in ("steps", "distance_m", "energy_J", "fell"):
        assert api[key] == cli[key], key  # bit for bit


@pytest.mark.slow
def test_robust_walks_a_minute_from_python_as_the_readme_says():
    summary = simulate(load_gains("robust"), duration=60).summary
    assert not summary["fell"] and summary["steps"] > 60


@pytest.mark.slow
@pytest.mark.parametrize("name", WITH_SETTINGS[:2])
def test_robustness_and_analyze_from_python_give_what_the_cli_gives(name, capfd):
    grid = Grid(**{**_OFF, "slopes": (2.0,), "mass_changes": (-10.0,)})
    api = robustness(name, duration=4.0, grid=grid, executor="serial").to_dict()
    proc = run_main(capfd, "robustness", "--gains", name, "--duration", "4", "--executor", "serial", "--json",
                   *[arg for a in AXES.values() if a.refereed for arg in (a.flag, "none")],
                   "--slopes", "2", "--mass-changes", "-10")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["cases"] == json.loads(json.dumps(api["cases"]))
    cycle = analyze(name, duration=6.0)
    proc = run_main(capfd, "analyze", "--gains", name, "--duration", "6", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["steps"] == cycle.to_dict()["steps"]


def test_a_config_key_goes_over_the_gain_sets_setting_key_by_key():
    settings = load_gain_set("robust").settings
    merged = settings_under(settings, {"robot": {"knee_damping": 1.0}})
    assert merged["robot"]["knee_damping"] == 1.0
    assert {k: v for k, v in merged["robot"].items() if k != "knee_damping"} == {
        k: v for k, v in settings["robot"].items() if k != "knee_damping"}  # fmt: skip
    sim = SimConfig.for_gains("robust", {"robot": {"knee_damping": 1.0}})
    assert sim.robot.knee_damping == 1.0 and sim.robot.hip_damping == settings["robot"]["hip_damping"]
    assert sim.controller.balance_feedback == settings["controller"]["balance_feedback"]
    assert SimConfig.for_gains("p0") == SimConfig()


def _gain_file(tmp_path, **tables):
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"gains": load_gains("p0").to_dict(), **tables}))
    return path


@pytest.mark.parametrize("tables, fragment", [
    ({"robot": {"foot_mass": "x"}}, "RobotSpec.foot_mass must be a number, got 'x'"),
    ({"robot": {"nope": 1}}, "unknown robot parameter 'nope' in the 'robot' entry of {g}"),
    ({"controller": {"control_period": -1}}, "controller.control_period must be > 0"),
    ({"initial": {"speed": 1e6}}, "initial.speed must be within +-5 m/s"),
])  # fmt: skip
@pytest.mark.parametrize("command", ["walk", "analyze", "learn"])
def test_a_bad_setting_in_a_gains_file_names_that_file_not_the_config(tmp_path, capfd, tables, fragment, command):
    """Was: "... (in [robot] of defaults)" -- a config the user never wrote, or the --config that does not hold it."""
    from _cli import assert_one_line_error

    gains = _gain_file(tmp_path, **tables)
    config = tmp_path / "c.toml"
    config.write_text("[robot]\nhip_damping = 0.3\n")
    args = {"walk": ["walk", "--gains", gains, "--duration", "0.1"], "analyze": ["analyze", "--gains", gains, "--config", config],
            "learn": ["learn", "--start", gains, "--max-evals", "1", "--out", tmp_path / "run"]}[command]  # fmt: skip
    proc = run_main(capfd, *args)
    assert_one_line_error(proc, fragment.format(g=gains))
    table = next(iter(tables))
    assert f"(in the '{table}' entry of {gains})" in proc.stderr or f"in the '{table}' entry of {gains};" in proc.stderr
    assert "defaults" not in proc.stderr and str(config) not in proc.stderr
    assert not (tmp_path / "run").exists()


def test_a_config_key_over_a_bad_gain_setting_still_walks(tmp_path):
    """The gain file's foot_mass = "x" is never used where the config names foot_mass: no error, as before."""
    gains = _gain_file(tmp_path, robot={"foot_mass": "x", "hip_damping": 0.3})
    sim = SimConfig.from_mapping({"robot": {"foot_mass": 0.2}}, gains=str(gains))
    assert sim.robot.foot_mass == 0.2 and sim.robot.hip_damping == 0.3


def test_the_api_names_the_gains_file_too(tmp_path):
    from biped.errors import BipedError

    gains = _gain_file(tmp_path, controller={"control_period": -1})
    with pytest.raises(BipedError, match=r"control_period must be > 0, got -1.0 \(in the 'controller' entry of .*g.json\)"):
        SimConfig.for_gains(str(gains))
    with pytest.raises(BipedError, match=r"\(in the 'controller' settings the gains carry\)"):
        SimConfig.for_gains(load_gains(gains))
