#!/usr/bin/env bash
# Runs a fixed set of the tools' main jobs with the binaries in BIN_DIR and
# keeps every output in OUT_DIR, so that two builds (e.g. before and after a
# refactor) can be compared with scripts/compare_outputs.py:
#   the demo's steps (mesh, render, generate, sample-poses, make-benchmark,
#   the shipped reinitializer's evaluation, tracking with overlays), a
#   300-frame tracking run of a combined sequence, tracking another hand (the
#   child) and the real SR305 frames, a SYNTHETIC --quick run and a
#   FINGERPAINT --quick run.
# Usage: scripts/regression_outputs.sh BIN_DIR OUT_DIR   (OUT_DIR must not exist)
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BIN_DIR OUT_DIR" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$(cd "$1" && pwd)"
out="$2"
[ -e "$out" ] && { echo "error: $out exists" >&2; exit 2; }
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cd "$root"
run() { echo "+ $*" >> "$out/commands.txt"; "$@"; }
run "$bin/handtrack-mesh" --shape adult_medium --output "$out/adult_medium.glb"
run "$bin/handtrack-render" --pose configs/poses/demo.json --hand "$out/adult_medium.glb" \
  --camera kinect_v2 --labels --output-dir "$out/render" --name demo
run "$bin/handtrack-generate" --count 300 --seed 5 --quiet --output "$out/heldout.h5"
run "$bin/handtrack-sample-poses" --count 24 --seed 7 --output "$out/prior.json"
run "$bin/handtrack-render" --pose "$out/prior.json" --noise camera --output-dir "$out/prior" \
  --name prior --sheet "$out/prior_sheet.png"
run "$bin/handtrack-make-benchmark" synthetic --count 50 --quiet --output "$out/synthetic"
run "$bin/handtrack-bench" reinit --model models/reinit/default.h5 --data "$out/heldout.h5" \
  --csv "$out/reinit_bench.csv" > "$out/reinit_bench.txt"
run "$bin/handtrack-make-benchmark" fingerpaint --frames 300 --subjects adult_medium \
  --quiet --output "$out/sequence"
run "$bin/handtrack-track" --input "$out/sequence/adult_medium/combined" --count 90 \
  --quiet --out "$out/track90/poses.jsonl" --overlay "$out/track90/overlay"
run "$bin/handtrack-track" --input "$out/sequence/adult_medium/combined" \
  --quiet --out "$out/track300/poses.jsonl"
# Data the tracker was not tuned on: another hand (the child) and the real
# SR305 frames of ../shared/data (when present), with overlays.
run "$bin/handtrack-make-benchmark" fingerpaint --frames 60 --subjects child \
  --quiet --output "$out/sequence_child"
run "$bin/handtrack-track" --input "$out/sequence_child/child/combined" \
  --hand child --quiet --out "$out/track_child/poses.jsonl"
sr305="$root/../shared/data/real_sr305"
if [ -d "$sr305/depth" ]; then
  run "$bin/handtrack-track" --input "$sr305/depth" --camera "$sr305/camera_sr305.yaml" \
    --quiet --out "$out/track_sr305/poses.jsonl" --overlay "$out/track_sr305/overlay"
fi
run "$bin/handtrack-bench" synthetic --quick --backend cpu --quiet --input "$out/synthetic" \
  --out "$out/bench_synthetic" > "$out/bench_synthetic.txt"
run "$bin/handtrack-bench" fingerpaint --quick --backend cpu --quiet --input "$out/sequence" \
  --out "$out/bench_fingerpaint" > "$out/bench_fingerpaint.txt"
echo "regression outputs in $out"
