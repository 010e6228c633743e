"""Where the foot lands against a -3 cm floor step's edge (helper "uprightg", upright.md section 6).

For each (gain set, edge x) it walks 8 s with the floor 3 cm lower from x on (the referee's edges at
phases 0.75 and 0.875 of step 5) and prints whether it fell and the support ankle's x minus the edge
just after support exchanges 5-8 (+: the ankle is past the edge).

Usage: python research/upright_g/edge_landing.py
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from fall_story import load_gait  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402
from biped.sim.terrain import Terrain  # noqa: E402

EDGES = (('robust-floor-start', 2.957), ('robust-floor-start', 3.014), ('upright-f', 3.118), ('upright-f', 3.18))


def main() -> None:
    for name, x in EDGES:
        g, robot, c, init = load_gait(name)
        t = simulate(g, duration=8, spec=robot, controller=c, initial=init, terrain=Terrain(floor_steps=((x,-0.03),)), record="full")
        ex = t.exchange_states
        # support ankle x just after each exchange
        rows=[]
        for s in ex:
            k=np.searchsorted(t.time, s.time+0.02)
            if k < len(t.time): rows.append((round(s.time,2), round(float(t.support_ankle_x[k])-x,3)))
        print(name, x, 'fell', t.summary['fell'], round(t.summary['balance_time_s'],2), 'ankle - edge after exchanges', rows[4:8])


if __name__ == "__main__":
    main()
