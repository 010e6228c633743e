"""The variants table of docs/explanation/step_feedback.md ("On the re-shipped robust") from variants.jsonl.

    python research/step4/table.py

One row per variant: the 20-walk MFPT of its 20-walk line (or the first 20 walks of its 60-walk line), the
60-walk MFPT where it has one, and the grid of its grid line (pushes at every phase, pushes survived of 144,
floor steps, starts).
"""

from __future__ import annotations

import json
from pathlib import Path

from biped.analysis.metastability import estimate_mfpt

HERE = Path(__file__).resolve().parent
ORDER = ["off", "base", "r=1", "r=0.1", "lim=2", "r=1+lim=8", "dur=60", "deadbeat", "deadbeat+x=0.5", "p=theta_sp2", "p=kpo",
         "p=theta_sp2,kpo,theta_sp3,omega_sp2", "p=theta_sp2,kpo,theta_sp3,balance_cd,balance_cv",
         "off+cfg=research/rough3/clearance.toml", "cfg=research/rough3/clearance.toml+tol=2",
         "cfg=research/rough3/clearance.toml+tol=2+r=1", "cfg=research/rough3/clearance.toml+tol=2+p=kpo",
         "cfg=research/rough3/push_off_step_refit.toml", "cfg=research/rough3/push_off_step_refit.toml+tol=2",
         "cfg=research/rough3/push_off_step_refit.toml+tol=2+r=1"]  # fmt: skip


def mfpt20(m: dict) -> str:
    steps = m["steps"][:20]
    fell = [True] * 20 if m["falls"] == m["seeds"] else None
    if fell is None:  # some walks did not fall: only a 20-walk line says which
        if m["seeds"] != 20:
            return "-"
        return f"{m['estimate']:.4g} ({m['low']:.1f}-{m['high']:.1f})"
    e = estimate_mfpt(steps, fell, warmup=5)
    return f"{e.estimate:.4g} ({e.low:.1f}-{e.high:.1f})"


def main() -> None:
    lines = [json.loads(line) for line in open(HERE / "variants.jsonl")]
    rows = {}
    for d in lines:
        r = rows.setdefault(d["variant"], {})
        if "mfpt" not in d:
            r["why"] = d.get("why", "")
            continue
        r.update({k: d[k] for k in ("model_open", "model_closed", "floquet_30s") if k in d})
        m = d["mfpt"]
        r["mfpt60" if m["seeds"] == 60 else "mfpt20"] = m
        if "pushes_survived" in d:
            r["grid"] = d
    for name in ORDER:
        r = rows.get(name)
        if r is None:
            continue
        if "mfpt20" not in r and "mfpt60" not in r:
            print(f"| {name} | refused: {r['why'][:60]}... | | | | | | |")
            continue
        model = f"{r['model_open']:.3f} -> {r['model_closed']:.3f}" if "model_open" in r else "(no feedback)"
        m20 = mfpt20(r.get("mfpt20") or r["mfpt60"])
        m60 = r.get("mfpt60")
        m60 = f"{m60['estimate']:.4g} ({m60['low']:.1f}-{m60['high']:.1f})" if m60 else ""
        g = r.get("grid")
        if g:
            p = g["pushes_every_phase_Ns"]
            push = f"{p['forward']:+g} / {p['backward']:+g} ({g['pushes_survived']})"
            f = g["floor_steps_phases"]
            floor = f"{f['-30mm']} / {f['+15mm']}"
            start = "{:g}-{:g}".format(*g["start_speed"]) if g["start_speed"] else "none"
        else:
            push = floor = start = ""
        print(f"| {name} | {model} | {r['floquet_30s']:.3f} | {m20} | {m60} | {push} | {floor} | {start} |")


if __name__ == "__main__":
    main()
