"""Prints docs/results.md's tables from the reports docs/results.sh wrote into DIR: per map,
obstacles and evaluation seed, the reference policies' rows and, for VNPLV, the mean and the
worst of the training seeds with the shield off and on."""
import glob
import json
import os
import sys

out = sys.argv[1]
HEAD = ("| policy | 0.01 | 0.02 | 0.04 | 0.08 | 0.16 | 0.32° | arrived | vessel | land | vanish "
        "| step limit | overrides /100 decisions |")
RULE = "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
NAMES = {
    "greedy-off": "greedy, shield off",
    "greedy-on": "greedy, shield on",
    "vvn": "VVN (`vvn.onnx`)",
}


def load(path):
    with open(path) as f:
        return json.load(f)


def cells(r):
    o = r["outcomes"]
    ov = r["shield_overrides"]["per_100_decisions"] or 0.0
    arrived = [b["arrived"] for b in r["ratd_by_bin"]]
    counts = [o["arrive"], o["obstacle"], o["land"], o["vanish"], o["step_limit"]]
    return arrived + counts, ov


def mean_path_km(r):
    return [b["mean_path_m"] / 1000.0 for b in r["ratd_by_bin"]]


for m in ["halifax", "halifax-wide"]:
    for ob in ["moving", "paper"]:
        for seed in [11, 13]:
            ref = os.path.join(out, f"greedy-off-{m}-{ob}-{seed}.json")
            if not os.path.exists(ref):
                continue
            paths = ", ".join(f"{d:.1f}" for d in mean_path_km(load(ref)))
            print(f"\n### {m}, `--obstacles {ob}`, `--seed {seed}`\n")
            print(f"Mean water path per bin, km: {paths}.\n")
            print(HEAD)
            print(RULE)
            for name, label in NAMES.items():
                f = os.path.join(out, f"{name}-{m}-{ob}-{seed}.json")
                if os.path.exists(f):
                    c, ov = cells(load(f))
                    print(f"| {label} | " + " | ".join(map(str, c)) + f" | {ov:.2f} |")
            for sh in ["off", "on"]:
                runs = sorted(glob.glob(os.path.join(out, f"vnplv-s*-{sh}-{m}-{ob}-{seed}.json")))
                if not runs:
                    continue
                rs = [cells(load(p)) for p in runs]
                n = len(rs)
                mean = [sum(r[0][i] for r in rs) / n for i in range(11)]
                # The worst seed per column: fewest arrivals, most failures, most overrides.
                worst = [min(r[0][i] for r in rs) for i in range(7)] + [
                    max(r[0][i] for r in rs) for i in range(7, 11)]
                ov = [r[1] for r in rs]
                print(f"| VNPLV, shield {sh}, mean of {n} seeds | "
                      + " | ".join(f"{v:.1f}" for v in mean) + f" | {sum(ov) / n:.2f} |")
                print(f"| VNPLV, shield {sh}, worst of {n} seeds | "
                      + " | ".join(map(str, worst)) + f" | {max(ov):.2f} |")
