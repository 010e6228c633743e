"""Two sampled-referee runs of the same seed compared sample by sample (the same draws).

    python research/heldout/paired.py A.json B.json

A and B are ``biped robustness --sample N --sample-seed S --json`` outputs of two gain sets (or configs) with the
same seed and ranges.  Prints one JSON object: survived in A and in B, the samples alive in B only and in A only
(with McNemar's exact two-sided p of those discordant pairs), and the survival of forward pushes, backward pushes
and rough ground above 0.75 cm in each.
"""

from __future__ import annotations

import json
import sys

from scipy.stats import binomtest


def groups(samples) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {"forward push": [], "backward push": [], "rough >= 0.75 cm": [], "fell before the push": []}
    for i, s in enumerate(samples):
        if "push" in s and s.get("push_placed"):
            out["forward push" if s["push"] > 0 else "backward push"].append(i)
        if s.get("rough", 0.0) >= 0.0075:
            out["rough >= 0.75 cm"].append(i)
    return out


def main(argv: list[str]) -> int:
    a, b = (json.load(open(p)) for p in argv[:2])
    sa, sb = a["samples"], b["samples"]
    if len(sa) != len(sb) or any(x.get("rough_seed") != y.get("rough_seed") for x, y in zip(sa, sb)):
        raise SystemExit("the two runs do not hold the same draws (give the same seed, N and ranges)")
    only_b = sum(1 for x, y in zip(sa, sb) if y["survived"] and not x["survived"])
    only_a = sum(1 for x, y in zip(sa, sb) if x["survived"] and not y["survived"])
    p = binomtest(only_b, only_a + only_b).pvalue if only_a + only_b else 1.0
    out = {"a": argv[0], "b": argv[1], "samples": len(sa), "survived_a": sum(s["survived"] for s in sa),
           "survived_b": sum(s["survived"] for s in sb), "alive_in_b_only": only_b, "alive_in_a_only": only_a,
           "mcnemar_p": p, "groups": {}}  # fmt: skip
    ga, gb = groups(sa), groups(sb)
    for name in ga:
        if name == "fell before the push":
            out["groups"][name] = [sum(1 for s in sa if "push" in s and not s.get("push_placed") and not s["survived"]),
                                   sum(1 for s in sb if "push" in s and not s.get("push_placed") and not s["survived"])]
            continue
        out["groups"][name] = {"a": f"{sum(sa[i]['survived'] for i in ga[name])} / {len(ga[name])}",
                               "b": f"{sum(sb[i]['survived'] for i in gb[name])} / {len(gb[name])}"}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
