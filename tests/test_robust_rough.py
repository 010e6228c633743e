"""The shipped `robust-rough`: robust-brake's gains and settings with the swing-foot clearance and the push-off
step law over them (research/brake/rb_clearance_pos45.toml), and what they are there for
(docs/explanation/research/rough.md section 14)."""

import json
import tomllib
from pathlib import Path

from biped.control.gains import load_gain_set
from biped.sim.simulate import simulate
from biped.sim.terrain import Terrain

from _cli import run_main
from _research import research_module

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "research" / "brake" / "rb_clearance_pos45.toml"


def test_it_is_robust_brake_with_the_rough_ground_config_over_it_and_its_writer_makes_this_file():
    brake, rough = load_gain_set("robust-brake"), load_gain_set("robust-rough")
    table = tomllib.loads(CONFIG.read_text())["controller"]
    assert set(table) == {"push_off_end", "swing_foot_pitch", "push_off_step", "push_off_step_gain",
                          "push_off_step_ref", "push_off_step_limit"}  # fmt: skip
    assert rough.gains == brake.gains and rough.settings["robot"] == brake.settings["robot"]
    assert dict(rough.settings["controller"]) == {**brake.settings["controller"], **table}
    assert rough.settings["controller"]["loading_brake"] == "stance-rate"  # the brake stays on
    ship = research_module("flight/ship.py")
    assert ship.robust_rough() == json.loads((ROOT / "biped" / "gains" / "robust-rough.json").read_text())


def test_biped_walk_of_robust_brake_with_the_config_is_the_shipped_set(capfd):
    a = run_main(capfd, "walk", "--gains", "robust-brake", "--config", CONFIG, "--duration", "3", "--json")
    b = run_main(capfd, "walk", "--gains", "robust-rough", "--duration", "3", "--json")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert json.loads(a.stdout) == json.loads(b.stdout)


def test_it_walks_rough_ground_that_fells_robust_brake():
    """On +-1 cm rough ground from the first footfall, ground seeds 5 and 7 fell robust-brake within 20 s;
    robust-rough, whose push-off ends at toe-off and whose swing foot is held toe-up, walks both."""
    for seed in (5, 7):
        terrain = Terrain.rough(0.01, seed)
        assert simulate("robust-brake", duration=20.0, record="fitness", terrain=terrain).summary["fell"], seed
        walk = simulate("robust-rough", duration=20.0, record="fitness", terrain=terrain)
        assert not walk.summary["fell"] and walk.summary["steps"] > 25, seed
