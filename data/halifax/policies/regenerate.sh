#!/bin/sh
# Retrains the shipped policies from scratch (see README.md beside this file for the measured
# times). Run from the repository root. The shipped files came from this command at commit
# 2a771eb; the CNN's training is not bit-reproducible, and at later commits this command gives
# other files (README.md has what it gave at a80d20a and how far runs spread).
set -eu
cargo build --release -p vnplv-trainer -p vnplv-tools
out=${TMPDIR:-/tmp}/vnplv-policies
# From scratch: vnplv-train refuses to overwrite an earlier run in the same folder.
rm -rf "$out"
./target/release/vnplv-train --algo vnplv --preset improved --steps 300000 --batch 32 --seed 1 --out "$out/vnplv"
./target/release/vnplv-train --algo vvn --preset improved --steps 100000 --seed 1 --threads 1 --out "$out/vvn"
cp "$out/vnplv/policy.onnx" data/halifax/policies/vnplv.onnx
cp "$out/vvn/policy.onnx" data/halifax/policies/vvn.onnx
cp "$out/vnplv/curves.png" data/halifax/policies/vnplv-curves.png
