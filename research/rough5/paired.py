"""Two MFPT runs on the same ground seeds, walk by walk: steps, falls, and the paired tests.

    python research/rough5/paired.py BASE.json OTHER.json

Each file is `biped robustness ... --mfpt H --mfpt-only [--mfpt-seeds N] --json`; the walks are paired by
seed (the referee's seeds are the same for every gait).  Prints the steps and falls of each, how many walks
the second walks longer / shorter, Wilcoxon's signed-rank p on the steps, and the exact binomial p on the
walks that fall in one run only.
"""

from __future__ import annotations

import argparse
import json

from scipy import stats


def walks(path: str) -> dict[int, dict]:
    return {w["seed"]: w for w in json.load(open(path))["metastability"]["walks"]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("base")
    p.add_argument("other")
    args = p.parse_args()
    a, b = walks(args.base), walks(args.other)
    seeds = sorted(set(a) & set(b))
    sa, sb = [a[s]["steps"] for s in seeds], [b[s]["steps"] for s in seeds]
    longer = sum(y > x for x, y in zip(sa, sb))
    shorter = sum(y < x for x, y in zip(sa, sb))
    only_a = sum(a[s]["fell"] and not b[s]["fell"] for s in seeds)
    only_b = sum(b[s]["fell"] and not a[s]["fell"] for s in seeds)
    print(json.dumps({
        "walks": len(seeds), "steps": [sum(sa), sum(sb)],
        "falls": [sum(a[s]["fell"] for s in seeds), sum(b[s]["fell"] for s in seeds)],
        "longer": longer, "shorter": shorter,
        "wilcoxon_p": float(stats.wilcoxon(sb, sa).pvalue) if longer + shorter else 1.0,
        "falls_only": [only_a, only_b],
        "binomial_p": float(stats.binomtest(only_a, only_a + only_b).pvalue) if only_a + only_b else 1.0,
    }))


if __name__ == "__main__":
    main()
