#!/bin/sh
# Reproduces the README's results table (one `vnplv eval --json` report per row) and
# docs/ratd.png. Run from the repository root; the paper-preset policy is trained first (about 46 s),
# as it is not shipped.
set -eu
cargo build --release -p vnplv-trainer -p vnplv-tools
out=${TMPDIR:-/tmp}/vnplv-results
mkdir -p "$out"
vnplv=./target/release/vnplv
if [ ! -f "$out/paper/policy.onnx" ]; then
    # An earlier training that stopped before its export left a checkpoint to refuse over.
    rm -rf "$out/paper"
    ./target/release/vnplv-train --algo vnplv --preset paper --steps 150000 --seed 1 --threads 1 --out "$out/paper"
fi
row() {
    name=$1
    shift
    $vnplv eval --missions-per-bin 100 --seed 1 --obstacles moving --json "$@" >"$out/$name.json"
    echo "$name: $(cat "$out/$name.json")"
}
row greedy-off --policy greedy --shield off
row greedy --policy greedy
row vvn --policy data/halifax/policies/vvn.onnx
row vnplv-paper --policy "$out/paper/policy.onnx"
row vnplv --policy data/halifax/policies/vnplv.onnx
row vnplv-off --policy data/halifax/policies/vnplv.onnx --shield off
row random --policy random
$vnplv chart --png docs/ratd.png "$out/greedy-off.json" "$out/greedy.json" "$out/vvn.json" \
    "$out/vnplv-paper.json" "$out/vnplv.json" \
    --names "greedy (no shield),greedy,VVN,VNPLV (paper preset),VNPLV"
