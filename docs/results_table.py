"""Prints the README's results tables from the reports docs/results.sh wrote into DIR."""
import glob
import json
import os
import sys

out = sys.argv[1]


def load(name):
    with open(os.path.join(out, name)) as f:
        return json.load(f)


def cells(r):
    o = r["outcomes"]
    s = r["shield_overrides"]["per_100_decisions"] or 0.0
    arrived = [b["arrived"] for b in r["ratd_by_bin"]]
    return arrived, o, s


for m in ["halifax", "halifax-wide"]:
    for ob in ["moving", "paper"]:
        for seed in [11, 13]:
            print(f"\n### {m}, --obstacles {ob}, seed {seed}\n")
            print("| policy | 0.01 | 0.02 | 0.04 | 0.08 | 0.16 | 0.32° | arrived | vessel | land | vanish | step limit | overrides /100 |")
            print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
            for name in ["greedy-off", "greedy-on", "vnplv-off", "vnplv-on", "vvn"]:
                f = f"{name}-{m}-{ob}-{seed}.json"
                if not os.path.exists(os.path.join(out, f)):
                    continue
                a, o, s = cells(load(f))
                print(f"| {name} | " + " | ".join(map(str, a)) +
                      f" | {o['arrive']} | {o['obstacle']} | {o['land']} | {o['vanish']} | {o['step_limit']} | {s:.2f} |")
            for sh in ["off", "on"]:
                runs = sorted(glob.glob(os.path.join(out, f"vnplv-s*-{sh}-{m}-{ob}-{seed}.json")))
                if not runs:
                    continue
                rs = [cells(load(os.path.basename(p))) for p in runs]
                n = len(rs)
                mean = [sum(r[0][i] for r in rs) / n for i in range(6)]
                worst = [min(r[0][i] for r in rs) for i in range(6)]
                arr = [r[1]["arrive"] for r in rs]
                col = [r[1]["obstacle"] for r in rs]
                ov = [r[2] for r in rs]
                print(f"| VNPLV {n} seeds, shield {sh}, mean | " + " | ".join(f"{v:.1f}" for v in mean) +
                      f" | {sum(arr)/n:.1f} | {sum(col)/n:.1f} | | | | {sum(ov)/n:.2f} |")
                print(f"| VNPLV {n} seeds, shield {sh}, worst | " + " | ".join(map(str, worst)) +
                      f" | {min(arr)} | {max(col)} | | | | {max(ov):.2f} |")
