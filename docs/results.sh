#!/bin/sh
# Reproduces the README's results tables: one `vnplv eval --json` report per row, on both
# shipped maps, among random moving traffic and among the paper's own vessels, then prints the
# tables (mean and worst of the three training seeds for VNPLV) and redraws docs/ratd.png.
# Run from the repository root. VNPLV_SEEDS names the folders of the three seeds' runs
# (`vnplv-train --algo vnplv --steps 300000 --batch 32 --seed S --threads 1 --out DIR`, as in
# data/halifax/policies/regenerate.sh); without it the shipped policy stands for all three.
set -eu
cargo build --release -p vnplv-trainer -p vnplv-tools
out=${TMPDIR:-/tmp}/vnplv-results
mkdir -p "$out"
vnplv=./target/release/vnplv
seeds=${VNPLV_SEEDS:-}
row() {
    name=$1
    map=$2
    obstacles=$3
    seed=$4
    shift 4
    f="$out/$name-$(basename "$map")-$obstacles-$seed.json"
    $vnplv eval --map "$map" --missions-per-bin 100 --seed "$seed" --obstacles "$obstacles" --json "$@" >"$f"
    echo "$f"
}
for map in data/halifax data/halifax-wide; do
    for obstacles in moving paper; do
        for seed in 11 13; do
            row greedy-off "$map" "$obstacles" "$seed" --policy greedy --shield off
            row greedy-on "$map" "$obstacles" "$seed" --policy greedy --shield on
            row vnplv-off "$map" "$obstacles" "$seed" --policy data/halifax/policies/vnplv.onnx --shield off
            row vnplv-on "$map" "$obstacles" "$seed" --policy data/halifax/policies/vnplv.onnx --shield on
            row vvn "$map" "$obstacles" "$seed" --policy data/halifax/policies/vvn.onnx
            k=1
            for dir in $seeds; do
                row "vnplv-s$k-off" "$map" "$obstacles" "$seed" --policy "$dir/policy.onnx" --shield off
                row "vnplv-s$k-on" "$map" "$obstacles" "$seed" --policy "$dir/policy.onnx" --shield on
                k=$((k + 1))
            done
        done
    done
done
python3 docs/results_table.py "$out"
$vnplv chart --png docs/ratd.png "$out/greedy-off-halifax-moving-11.json" \
    "$out/greedy-on-halifax-moving-11.json" "$out/vvn-halifax-moving-11.json" \
    "$out/vnplv-off-halifax-moving-11.json" "$out/vnplv-on-halifax-moving-11.json" \
    --names "greedy (no shield),greedy (shield),VVN,VNPLV (no shield),VNPLV (shield)"
