#!/usr/bin/env bash
# Set-up, build, then the main job on shipped defaults: build the default
# hand mesh, render the demo poses (depth EXR/PNG, false colour, labels),
# generate a small training set and a contact sheet of prior samples,
# evaluate the shipped reinitializer on fresh RoIs, and track a generated
# FINGERPAINT-style sequence with overlays and its mean joint error, all
# into out/demo/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
out="${OUT_DIR:-$root/out/demo}"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
bin="$build/bin"
mkdir -p "$out"
"$bin/handtrack-mesh" --shape adult_medium --output "$out/adult_medium.glb"
"$bin/handtrack-render" --pose "$root/configs/poses/demo.json" \
  --hand "$out/adult_medium.glb" --camera kinect_v2 --labels \
  --output-dir "$out" --name demo
# A small training set (the full size is --count 100000).
"$bin/handtrack-generate" --count 2000 --output "$out/train.h5"
"$bin/handtrack-sample-poses" --count 24 --seed 7 --output "$out/prior.json"
"$bin/handtrack-render" --pose "$out/prior.json" --noise camera --output-dir "$out/prior" \
  --name prior --sheet "$out/prior_sheet.png"
# Small SYNTHETIC and FINGERPAINT benchmarks (full: --count 1000, --frames 300).
"$bin/handtrack-make-benchmark" synthetic --count 50 --output "$out/synthetic"
"$bin/handtrack-make-benchmark" fingerpaint --frames 30 --output "$out/fingerpaint"
# The shipped reinitializer on 300 fresh held-out RoIs (seed 5; the model
# was trained on seed 1): layer-1 accuracy, layer-2 errors, best of 100.
"$bin/handtrack-generate" --count 300 --seed 5 --quiet --output "$out/heldout.h5"
"$bin/handtrack-bench" reinit --model "$root/models/reinit/default.h5" \
  --data "$out/heldout.h5" --csv "$out/reinit_bench.csv"
# Track a 90-frame 'combined' sequence (global motion and changing fingers)
# of the default hand with the shipped models at the paper's settings
# (100 particles x 30 generations, 64x64 RoIs), then score it.
"$bin/handtrack-make-benchmark" fingerpaint --frames 90 --subjects adult_medium \
  --quiet --output "$out/sequence"
mkdir -p "$out/track"
"$bin/handtrack-track" --input "$out/sequence/adult_medium/combined" \
  --out "$out/track/poses.jsonl" --overlay "$out/track/overlay" \
  --video "$out/track/track.mp4"
python3 "$root/scripts/joint_error.py" "$out/track/poses.jsonl" \
  "$out/sequence/adult_medium/combined/ground_truth.jsonl" | tee "$out/track/joint_error.txt"
echo "demo: outputs in $out (demo_*_colour.png, demo_*_labels_colour.png, prior_sheet.png and track/overlay/*.png and track/track.mp4 to look at; train.h5, synthetic/, fingerpaint/, reinit_bench.csv, track/poses.jsonl, track/joint_error.txt)"
