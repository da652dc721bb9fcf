#!/bin/sh
# Reproduces docs/ablation.md: trains one VNPLV policy per local-view layout and training
# shield (150,000 steps, seed 1, one thread each, two at a time), then evaluates each with
# the shield off on seed 11 (never a training seed), 100 missions a bin, among random moving
# traffic and among the paper's own vessels. Run from the repository root; about 45 minutes
# on 2 cores. Set ABLATION_OUT to keep the runs elsewhere than $TMPDIR/vnplv-ablation.
set -eu
cargo build --release -p vnplv-trainer -p vnplv-tools
out=${ABLATION_OUT:-${TMPDIR:-/tmp}/vnplv-ablation}
mkdir -p "$out"
train() {
    name=$1
    shift
    if [ ! -f "$out/$name/policy.onnx" ]; then
        rm -rf "$out/$name"
        ./target/release/vnplv-train --algo vnplv --steps 150000 --batch 32 --seed 1 --threads 1 \
            --out "$out/$name" "$@" >"$out/$name.log" 2>&1
    fi
}
train snapshot --view snapshot &
train next --view next &
wait
train swept --view swept &
train zone --view zone &
wait
train zone-shield-on --view zone --train-shield on &
train zone-penalised --view zone --train-shield penalised &
wait
for name in snapshot next swept zone zone-shield-on zone-penalised; do
    for obstacles in moving paper; do
        ./target/release/vnplv eval --policy "$out/$name/policy.onnx" --missions-per-bin 100 \
            --seed 11 --obstacles "$obstacles" --shield off --json >"$out/$name-$obstacles.json"
        echo "$name $obstacles: $(cat "$out/$name-$obstacles.json")"
    done
done
