"""The trade-off table of the gaits found by benchmarks/robust_search.py, refereed on the held-out grid.

For every gait file given (default: every ``benchmarks/gaits/*.json``), runs
``robust_search.py grid --floquet`` at the default 1 ms step (the 60 s walk,
the held-out pushes, slopes, start speeds, masses and friction, and
``biped analyze``'s Floquet multipliers), then prints JSON with one row per
gait and, under ``"markdown"``, the table as docs/research/robust_gaits.md
shows it: speed, cost of transport, the largest push survived at every phase
in each direction, the survived ranges, the support foot's flat fraction,
joints out of range and max |Floquet multiplier|.

Usage: nice -n 15 python benchmarks/gait_table.py [GAIT.json ...] [--workers 2] [--out runs/gait_table]
       [--plot docs/research/tradeoff.png] [--from-reports]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import robust_search  # noqa: E402 (the sibling script)


def _grid_args(gains: str, workers: int) -> argparse.Namespace:
    return argparse.Namespace(gains=gains, timestep=0.001, long=60.0, push_step=10, after=15.0, duration=20.0,
                              workers=workers, shift=0.0, floquet=True)  # fmt: skip


def row(name: str, report: dict) -> dict:
    walk = report["long_walk"]
    push = report.get("largest_push_Ns", {}).get("every phase", {"forward": 0.0, "backward": 0.0})
    floquet = report.get("floquet", {})
    return {
        "gait": name,
        "walks_60s": not walk["fell"],
        "balance_time_s": walk["balance_time_s"],
        "speed_mps": walk["mean_speed_mps"],
        "cost_of_transport": walk["cost_of_transport"],
        "push_forward_Ns": push["forward"],
        "push_backward_Ns": push["backward"],
        "pushes_within_4Ns": report.get("pushes_within_4Ns"),
        "slopes_deg": report["ranges"]["slope"],
        "start_speeds_mps": report["ranges"]["speed"],
        "masses": report["ranges"]["mass"],
        "frictions": report["ranges"]["friction"],
        "foot_flat_fraction": walk["foot_flat_fraction"],
        "joints_out_of_range": walk["joints_out_of_range"],
        "max_floquet": floquet.get("max_floquet"),
        "max_floquet_interval": floquet.get("max_floquet_interval"),
        "torso_pitch_mean_rad": walk["torso_pitch_rad"]["mean"],
    }


def markdown(rows: list[dict]) -> str:
    def rng(r):
        return f"{r[0]:g} .. {r[1]:g}"

    def num(v, fmt):
        return "-" if v is None else format(v, fmt)

    lines = [
        "| gait | 60 s | speed (m/s) | CoT | push at every phase (N s) | slopes (deg) | start speeds (m/s) | masses (x) | friction | foot flat | joints out of range | max abs Floquet (interval) | torso lean (rad) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        interval = r["max_floquet_interval"]
        floquet = num(r["max_floquet"], ".2f") + (f" ({interval[0]:.2f} .. {interval[1]:.2f})" if interval else "")
        lines.append(
            f"| {r['gait']} | {'walks' if r['walks_60s'] else 'falls at %.1f s' % r['balance_time_s']} | "
            f"{r['speed_mps']:.3f} | {num(r['cost_of_transport'], '.3f')} | +{r['push_forward_Ns']:g} / {r['push_backward_Ns']:g} | "
            f"{rng(r['slopes_deg'])} | {rng(r['start_speeds_mps'])} | {rng(r['masses'])} | {r['frictions'][0]:g} .. {r['frictions'][1]:g} | "
            f"{100 * r['foot_flat_fraction']:.0f} % | {', '.join(r['joints_out_of_range']) or 'none'} | {floquet} | {r['torso_pitch_mean_rad']:.2f} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> None:
    """Speed against cost of transport, each gait labelled with its worst-case pushes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for r in rows:
        worst = min(r["push_forward_Ns"], -r["push_backward_Ns"])
        feedback = not r["gait"].startswith(("paper-laws", "stage-A"))
        ax.scatter(r["speed_mps"], r["cost_of_transport"], s=40 + 40 * worst, marker="o" if feedback else "s",
                   color="tab:blue" if feedback else "tab:orange", alpha=0.8)  # fmt: skip
        ax.annotate(f"{r['gait']}\n+{r['push_forward_Ns']:g}/{r['push_backward_Ns']:g} N s", (r["speed_mps"], r["cost_of_transport"]),
                    textcoords="offset points", xytext=(6, 4), fontsize=8)  # fmt: skip
    ax.set_xlabel("mean speed over 60 s (m/s)")
    ax.set_ylabel("cost of transport (eq. 9 work / m g d)")
    ax.set_title("gaits on the 0.3 N m s/rad robot: circles with balance feedback, squares laws (1)-(5) alone;\n"
                 "size and label: the largest push survived at every phase of the step", fontsize=9)  # fmt: skip
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gaits", nargs="*")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="runs/gait_table", help="each gait's full grid report is written here")
    parser.add_argument("--plot", help="also draw speed against cost of transport into this PNG")
    parser.add_argument("--from-reports", action="store_true", help="read the grid reports already in --out instead of running them")
    args = parser.parse_args()
    gaits = args.gaits or sorted(str(p) for p in (Path(__file__).resolve().parent / "gaits").glob("*.json"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for path in gaits:
        name = Path(path).stem
        if args.from_reports:
            report = json.loads((out / f"{name}.json").read_text())
        else:
            report = robust_search.grid(_grid_args(path, args.workers))
            (out / f"{name}.json").write_text(json.dumps(report, indent=1, default=str))
        rows.append(row(name, report))
    if args.plot:
        plot(rows, Path(args.plot))
    print(json.dumps({"rows": rows, "markdown": markdown(rows)}, indent=1))


if __name__ == "__main__":
    main()
