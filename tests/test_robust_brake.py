"""The shipped `robust-brake`: robust's gains and settings with the loading brake's config over them, and
what the brake is there for (docs/explanation/research/loading_brake.md)."""

import json
import tomllib
from pathlib import Path

from biped.control.gains import load_gain_set
from biped.sim.axes import step_at
from biped.sim.simulate import simulate

from _cli import run_main
from _research import research_module

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "research" / "brake" / "brake.toml"


def test_it_is_robust_with_the_brake_config_over_it_and_its_writer_makes_this_file():
    robust, brake = load_gain_set("robust"), load_gain_set("robust-brake")
    table = tomllib.loads(CONFIG.read_text())["controller"]
    assert set(table) == {"loading_brake", "loading_brake_gain", "loading_brake_ref", "loading_brake_from"}
    assert brake.gains == robust.gains and brake.settings["robot"] == robust.settings["robot"]
    assert dict(brake.settings["controller"]) == {**robust.settings["controller"], **table}
    ship = research_module("brake/ship.py")
    assert ship.robust_brake() == json.loads((ROOT / "biped" / "gains" / "robust-brake.json").read_text())


def test_biped_walk_of_robust_with_the_config_is_the_shipped_set(capfd):
    """The provenance's command: `biped walk --gains robust --config research/brake/brake.toml` walks what
    `--gains robust-brake` walks, to the last digit."""
    a = run_main(capfd, "walk", "--gains", "robust", "--config", CONFIG, "--duration", "3", "--json")
    b = run_main(capfd, "walk", "--gains", "robust-brake", "--duration", "3", "--json")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert json.loads(a.stdout) == json.loads(b.stdout)


def test_it_survives_the_forward_push_robust_falls_to_and_walks_robusts_gait_unpushed():
    """+3 N s at phase 3/8 of the referee's step (from exchange 5) fells robust and not robust-brake; unpushed,
    the brake barely acts: the 8 s walks agree to 1 % in distance (0.65 %)."""
    robust, brake = simulate("robust", duration=8.0), simulate("robust-brake", duration=8.0)
    assert abs(brake.summary["distance_m"] / robust.summary["distance_m"] - 1.0) < 0.01
    for name, nominal, falls in (("robust", robust, True), ("robust-brake", brake, False)):
        t5, period, _, _ = step_at(nominal, 5)
        assert simulate(name, duration=8.0, push=(t5 + 0.375 * period, 3.0)).summary["fell"] is falls, name
