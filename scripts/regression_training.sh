#!/usr/bin/env bash
# Trains every part of the reinitializer on a small generated set with the
# binaries in BIN_DIR (ferns, forest and jungle layer 1, two layer-2 slices,
# a segmenter, a bundle) into OUT_DIR, for scripts/compare_outputs.py: a
# refactor of the training code must leave every model table identical.
# Usage: scripts/regression_training.sh BIN_DIR OUT_DIR   (OUT_DIR must not exist)
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BIN_DIR OUT_DIR" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$(cd "$1" && pwd)"
out="$2"
[ -e "$out" ] && { echo "error: $out exists" >&2; exit 2; }
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cd "$root"
run() { echo "+ $*" >> "$out/commands.txt"; "$@" > /dev/null; }
run "$bin/handtrack-generate" --count 600 --seed 3 --quiet --output "$out/train.h5"
run "$bin/handtrack-generate" --count 40 --seed 4 --full-frames --quiet --output "$out/frames.h5"
run "$bin/handtrack-train" --stage layer1 --model ferns --ferns 8 --bits 6 --epochs 2 \
  --data "$out/train.h5" --quiet --output "$out/ferns.h5"
run "$bin/handtrack-train" --stage layer1 --model forest --trees 2 --depth 8 \
  --data "$out/train.h5" --quiet --output "$out/forest.h5"
run "$bin/handtrack-train" --stage layer1 --model jungle --dags 2 --width 32 --depth 8 \
  --data "$out/train.h5" --quiet --output "$out/jungle.h5"
run "$bin/handtrack-train" --stage layer2 --bins 0-63 --width 16 --depth 6 \
  --data "$out/train.h5" --quiet --output "$out/l2a.h5"
run "$bin/handtrack-train" --stage layer2 --bins 64-127 --width 16 --depth 6 \
  --data "$out/train.h5" --quiet --output "$out/l2b.h5"
run "$bin/handtrack-train" --stage segmenter --trees 2 --depth 8 \
  --data "$out/frames.h5" --quiet --output "$out/seg.h5"
run "$bin/handtrack-train" --stage bundle --output "$out/bundle.h5" \
  "$out/seg.h5" "$out/jungle.h5" "$out/l2a.h5" "$out/l2b.h5"
echo "training outputs in $out"
