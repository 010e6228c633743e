"""research/terrain_filmstrips.py: its step-down edges are where research/upright_targets.py put the phases it names,
and what each filmstrip's walk did agrees with that referee's verdict at the phase."""

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
sys.path.insert(0, str(ROOT / "research"))
import terrain_filmstrips  # noqa: E402  (research/terrain_filmstrips.py)

TARGETS = json.loads((ROOT / "docs/results/upright_targets.json").read_text())["result"]
FILMSTRIPS = json.loads((ROOT / "docs/results/terrain_filmstrips.json").read_text())["result"]
PHASES = {"upright_step_down_survives": ("upright", 0.5), "upright_step_down_falls": ("upright", 0.0),
          "robust_step_down_survives": ("robust-v1", 0.0), "robust_step_down_falls": ("robust-v1", 0.5)}  # fmt: skip


@pytest.mark.parametrize("key", sorted(PHASES))
def test_step_down_edge_is_the_phase_it_names_and_the_walk_agrees_with_the_referee(key):
    gait, phase = PHASES[key]
    target = TARGETS[gait]
    _, (flag, value), _ = terrain_filmstrips.WALKS[key]
    x, dz = (float(v) for v in value.split(","))
    assert flag == "--floor-step" and dz == -0.03
    # by hand: the support ankle at exchange 5 plus the phase times the step length, to the millimetre
    assert x == pytest.approx(target["edge_x_m"] + phase * target["step_length_m"], abs=5e-4)
    verdict = next(w for w in target["floor_steps"]["-30mm"]["walks"] if w["phase"] == phase)
    assert verdict["fell"] is FILMSTRIPS[key]["fell"] is key.endswith("_falls")


def test_every_walk_has_its_filmstrip_in_the_docs():
    assert set(FILMSTRIPS) == set(terrain_filmstrips.WALKS)
    for key, entry in FILMSTRIPS.items():
        assert entry["image"] == f"terrain_{key}.png" and (ROOT / "docs/images" / entry["image"]).is_file()
        assert entry["command"].startswith(f"biped walk --gains {terrain_filmstrips.WALKS[key][0]} --duration 8 ")
