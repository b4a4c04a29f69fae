#!/usr/bin/env python3
"""Read the error curves of an `ilirl paper --out` recording back with the official Rerun SDK
and assert that they equal the numbers in the summary JSON.

Usage: read_back.py RECORDING.rrd SUMMARY.json
"""
import json
import sys

from rerun.experimental import RrdReader


def prefix(e):
    p = e["env"]
    if e["suboptimal"] > 0:
        p += f"-sub{round(e['suboptimal'] * 100)}"
    if e["slip"] > 0 or e["mc_rollouts"] is not None:
        p += "-mc"
    return p


def main() -> int:
    rrd, summary = sys.argv[1], sys.argv[2]
    store = RrdReader(rrd).stream().collect()
    doc = json.load(open(summary))
    checked = 0
    for e in doc["experiments"]:
        for s in e["strategies"]:
            for metric, key in [("feature_error", "feature_error_curve_mean"), ("reward_error", "reward_error_curve_mean")]:
                path = f"/{prefix(e)}/metrics/{s['strategy']}/{metric}"
                table = store.reader(index="step", contents=path).to_arrow_table()
                column = f"{path}:Scalars:scalars"
                steps = table["step"].to_pylist()
                values = [v[0] for v in table[column].to_pylist()]
                expected = s[key]
                if steps != list(range(len(expected))) or values != expected:
                    print(f"MISMATCH {path}: {len(values)} values vs {len(expected)} in the summary")
                    return 1
                checked += 1
    print(f"read back {checked} curves from {rrd}: all equal to {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
