#!/usr/bin/env python3
"""Check the paper's orderings that our reduced, fixed-seed `ilirl paper` runs reproduce.

Usage: check_orderings.py SUMMARY.json {minibatch|global}
Each expectation compares final mean feature errors; exits 1 if any fails.
"""
import json
import sys

# (environment, suboptimal, slip, left strategy, right strategy): left's error < right's.
# For SPIRL the right-hand "batch@" means the batch learner after the same number of steps.
EXPECT = {
    "global": [
        ("hanoi", 0.0, 0.0, "r-cirl", "random"),
        ("hanoi", 0.0, 0.0, "p-cirl", "random"),
        ("grid1", 0.0, 0.0, "r-cirl", "random"),
        ("grid3", 0.3, 0.0, "r-cirl", "random"),
        ("hanoi", 0.0, 0.0, "spirl-0.01", "batch@"),
        ("hanoi", 0.0, 0.0, "spirl-0.1", "batch@"),
    ]
    + [(e, s, p, "random", "anti-r") for (e, s, p) in
       [("grid1", 0, 0), ("grid2", 0, 0), ("grid3", 0, 0), ("hanoi", 0, 0), ("grid3", 0.1, 0), ("grid3", 0.3, 0), ("grid3", 0, 0.2)]],
    "minibatch": [
        (e, s, p, "random", "anti-r") for (e, s, p) in [("grid1", 0, 0), ("grid3", 0, 0), ("hanoi", 0, 0), ("grid3", 0.3, 0)]
    ]
    + [(e, 0, 0, "batch", "random") for e in ["grid1", "grid2", "grid3"]],
}


def main() -> int:
    path, mode = sys.argv[1], sys.argv[2]
    doc = json.load(open(path))
    failed = 0
    for env, sub, slip, left, right in EXPECT[mode]:
        exp = next(e for e in doc["experiments"] if e["env"] == env and e["suboptimal"] == sub and e["slip"] == slip)
        by = {s["strategy"]: s for s in exp["strategies"]}
        a = by[left]["final_feature_error_mean"]
        if right == "batch@":
            b = by[left]["baseline_feature_error_mean"]
        else:
            b = by[right]["final_feature_error_mean"]
        ok = a < b
        failed += not ok
        print(f"{'PASS' if ok else 'FAIL'}  {env:5} sub={sub} slip={slip}: {left} {a:.4f} < {right} {b:.4f}")
    print(f"{len(EXPECT[mode]) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
