"""Filmstrips of gaits over a floor step down and on rough ground, made by ``biped walk`` (issue 17's report).

For every walk below this runs ``biped walk --gains NAME --duration D
(--floor-step X,DZ | --rough H,SEED) --out DIR --no-animation --json``, copies
its ``filmstrip.png`` (which draws the ground as it is) to
``docs/images/terrain_<key>.png``, and writes what each walk did (fell or not,
when, steps, distance) with its command as a results document
(``docs/results/terrain_filmstrips.json``).

The step-down edges sit where ``research/upright_targets.py`` put them: the
support ankle's x at support exchange 5 plus a phase times the step length
(``docs/results/upright_targets.json``: ``upright`` 2.904 m + phase x 0.558 m,
``robust-v1`` (the ``robust`` shipped until issue 17) 2.542 m + phase x 0.478 m; ``robust-floor-start``
and issue 17's ``robust``, measured the same way by ``research.upright_targets.edges``, 2.512 m + phase
x 0.457 m and 2.506 m + phase x 0.458 m), at one phase each gait survives there and one it does not
(``robust-floor-start`` and ``robust`` survive every phase: they are shown at 0.5, where ``robust-v1``
falls; ``robust-rough``'s, 2.280 m + phase x 0.397 m, likewise).

Usage:
  nice -n 10 python research/terrain_filmstrips.py [--out docs/results/terrain_filmstrips.json] [--images docs/images]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from biped.outputs import command_line, results_document

DURATION = 8.0  # s, every walk: past the edge (~4.5 s) or about 12 steps of rough ground
ROUGH = "0.01,3"  # +-1 cm, changing every 0.1 m, seed 3 (the uneven-ground how-to's seed; upright falls after 4 steps)
ROUGH5 = "0.01,5"  # the same with seed 5: robust-brake falls at 5.9 s, robust-rough walks (tests/test_robust_rough.py)

#: key -> (gain set, the terrain flag and its value, what it shows)
WALKS = {
    "upright_step_down_survives": ("upright", ("--floor-step", "3.183,-0.03"), "upright, 3 cm step down at phase 0.5"),
    "upright_step_down_falls": ("upright", ("--floor-step", "2.904,-0.03"), "upright, 3 cm step down at phase 0"),
    "robust_step_down_survives": ("robust-v1", ("--floor-step", "2.542,-0.03"), "robust-v1, 3 cm step down at phase 0"),
    "robust_step_down_falls": ("robust-v1", ("--floor-step", "2.781,-0.03"), "robust-v1, 3 cm step down at phase 0.5"),
    "upright_rough": ("upright", ("--rough", ROUGH), "upright, +-1 cm rough ground, seed 3"),
    "robust_rough": ("robust-v1", ("--rough", ROUGH), "robust-v1, +-1 cm rough ground, seed 3"),
    # robust-floor-start (issue 17's targets 4, 5, 8): its exchange 5 at 2.512 m, step 0.457 m
    "robust_floor_start_step_down": ("robust-floor-start", ("--floor-step", "2.740,-0.03"),
                                     "robust-floor-start, 3 cm step down at phase 0.5"),
    "robust_floor_start_rough": ("robust-floor-start", ("--rough", ROUGH),
                                 "robust-floor-start, +-1 cm rough ground, seed 3"),
    # issue 17's re-shipped robust (= robust-hold): its exchange 5 at 2.506 m, step 0.458 m
    "robust_hold_step_down": ("robust", ("--floor-step", "2.735,-0.03"), "robust (issue 17), 3 cm step down at phase 0.5"),
    "robust_hold_rough": ("robust", ("--rough", ROUGH), "robust (issue 17), +-1 cm rough ground, seed 3"),
    # robust-rough (rough.md section 14): its exchange 5 at 2.280 m, step 0.397 m; and rough ground of seed 5,
    # from the first footfall, where robust-brake (the same gains without the clearance laws) falls
    "robust_rough_step_down": ("robust-rough", ("--floor-step", "2.478,-0.03"),
                               "robust-rough, 3 cm step down at phase 0.5"),
    "robust_brake_rough5": ("robust-brake", ("--rough", ROUGH5), "robust-brake, +-1 cm rough ground, seed 5"),
    "robust_rough_rough5": ("robust-rough", ("--rough", ROUGH5), "robust-rough, +-1 cm rough ground, seed 5"),
}


def walk(key: str, images: Path) -> dict:
    """Walks one entry of :data:`WALKS`, copies its filmstrip into ``images`` and returns what it did."""
    name, (flag, value), what = WALKS[key]
    args = ["walk", "--gains", name, "--duration", f"{DURATION:g}", flag, value]
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "biped", *args, "--out", tmp, "--no-animation", "--json"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            sys.exit(f"research/terrain_filmstrips.py: biped {' '.join(args)} failed: {proc.stderr.strip()[-300:]}")
        summary = json.loads(proc.stdout)
        image = images / f"terrain_{key}.png"
        shutil.copyfile(Path(tmp) / "filmstrip.png", image)
    return {"what": what, "command": "biped " + " ".join(args) + " --out DIR", "image": image.name,
            **{k: summary[k] for k in ("fell", "fall_reason", "balance_time_s", "steps", "distance_m")}}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="research/terrain_filmstrips.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/results/terrain_filmstrips.json", help="the results document")
    parser.add_argument("--images", default="docs/images", help="folder for the terrain_<key>.png filmstrips")
    args = parser.parse_args(argv)
    images = Path(args.images)
    images.mkdir(parents=True, exist_ok=True)
    result = {key: walk(key, images) for key in WALKS}
    doc = results_document(result, command=command_line("research/terrain_filmstrips.py", argv, drop="--out"))
    Path(args.out).write_text(json.dumps(doc, indent=2) + "\n")
    for key, entry in result.items():
        print(f"{key}: {'fell at %.2f s' % entry['balance_time_s'] if entry['fell'] else 'walked'} "
              f"({entry['steps']} steps, {entry['distance_m']:.2f} m)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
