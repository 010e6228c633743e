"""One MFPT estimate of a gain set with a [controller] table over its own, as one JSON line.

    python research/rough/mfpt_sweep.py '{"push_off_end": "toe-off", "swing_foot_pitch": -0.05}' 0.01 robust-floor-start 60

Arguments: the controller keys (JSON), the rough height H (m), the gain set (default
robust-floor-start), the walks (seeds 0..N-1, default 60).  The walks are biped robustness
--mfpt's (biped.experiments.metastability.mfpt: up to 120 s, 5 warm-up steps on the flat), run
serially.  research/rough/sweep_*_60seeds.jsonl hold the lines docs/explanation/research/rough.md quotes.
"""

import json
import sys
import time

from biped.control.gains import load_gains
from biped.experiments.metastability import MFPTConfig, mfpt
from biped.sim.config import SimConfig

name = sys.argv[3] if len(sys.argv) > 3 else "robust-floor-start"
gains = load_gains(name)
controller = json.loads(sys.argv[1])
height = float(sys.argv[2])
seeds = int(sys.argv[4]) if len(sys.argv) > 4 else 60
sim = SimConfig.for_gains(gains, {"controller": controller} if controller else None)
start = time.time()
result = mfpt(gains, MFPTConfig(height=height, seeds=seeds), sim=sim, executor="serial")
print(json.dumps({"gains": name, "controller": controller, "height": height, "seeds": seeds, "summary": str(result),
                  "estimate": result.estimate.estimate, "low": result.estimate.low, "high": result.estimate.high,
                  "wall_s": round(time.time() - start)}), flush=True)  # fmt: skip
