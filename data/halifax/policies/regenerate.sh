#!/bin/sh
# Retrains the shipped policies from scratch (see README.md beside this file for the measured
# times and results). Run from the repository root. VNPLV is trained with three seeds, one
# thread each (two at a time on a 2-core machine); the shipped file is seed 1's, named before
# any was evaluated. The CNN's training is not bit-reproducible across machines: this command
# reproduces the method and its spread, not the bytes.
set -eu
cargo build --release -p vnplv-trainer -p vnplv-tools
out=${TMPDIR:-/tmp}/vnplv-policies
# From scratch: vnplv-train refuses to overwrite an earlier run in the same folder.
rm -rf "$out"
vnplv() {
    ./target/release/vnplv-train --algo vnplv --preset improved --view zone --steps 300000 \
        --batch 32 --seed "$1" --threads 1 --out "$out/vnplv-s$1"
}
vnplv 1 &
vnplv 2 &
wait
vnplv 3
./target/release/vnplv-train --algo vvn --preset improved --steps 100000 --seed 1 --threads 1 --out "$out/vvn"
cp "$out/vnplv-s1/policy.onnx" data/halifax/policies/vnplv.onnx
cp "$out/vvn/policy.onnx" data/halifax/policies/vvn.onnx
cp "$out/vnplv-s1/curves.png" data/halifax/policies/vnplv-curves.png
