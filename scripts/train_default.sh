#!/usr/bin/env bash
# Reproduces the shipped reinitializer, models/reinit/default.h5, with the
# project's own tools (docs/reinitializer.md): a 500k training set, a 10k
# held-out set and 5k full frames for the segmenter, then every stage, the
# bundle and the evaluation table (written beside the model as
# default_bench.csv). Layer 1 (the network) trains on all 500k samples,
# layer 2 on the first 100k (one generator stream, so `bundle` accepts
# them together). About 2.5 hours on 2 cores: generation 22 min, layer 1
# 47 min, layer 2 about an hour.
#
# The training set and the segmenter's frames are shape-varied: half of the
# samples are rendered with the default hand (adult_medium), half with one of
# 128 random hands (seeds 1-128, docs/hand_model.md "Random shapes"). The
# held-out set is adult_medium alone, comparable with earlier tables.
#
#   scripts/train_default.sh [WORK_DIR]     (default: out/train_default)
#
# Generated sets already in WORK_DIR are reused (generation is
# deterministic: same seed, same file). MODEL_OUT overrides the output.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
work="${1:-$root/out/train_default}"
model="${MODEL_OUT:-$root/models/reinit/default.h5}"
bin="$build/bin"
"$root/scripts/build.sh"
mkdir -p "$work" "$(dirname "$model")"

gen() {  # gen FILE ARGS...: generate unless present
  local file="$1"; shift
  if [ -f "$work/$file" ]; then
    echo "reusing $work/$file"
  else
    "$bin/handtrack-generate" --output "$work/$file" "$@"
  fi
}
start=$(date +%s)
shapes=(--shapes 128 --shape-seed 1 --base-share 0.5)
gen train500k_shapes128.h5 --count 500000 --seed 1 "${shapes[@]}"
gen val10k.h5 --count 10000 --seed 2
gen frames5k_shapes128.h5 --count 5000 --seed 3 --full-frames "${shapes[@]}"
generated=$(date +%s)

"$bin/handtrack-train" --stage segmenter --data "$work/frames5k_shapes128.h5" \
  --trees 3 --depth 18 --pixels 200 --output "$work/segmenter.h5"
"$bin/handtrack-train" --stage layer1 --model cnn --epochs 4 \
  --data "$work/train500k_shapes128.h5" --output "$work/layer1.h5"
"$bin/handtrack-train" --stage layer2 --data "$work/train500k_shapes128.h5" \
  --count 100000 --output "$work/layer2.h5"
"$bin/handtrack-train" --stage bundle --output "$model" \
  "$work/segmenter.h5" "$work/layer1.h5" "$work/layer2.h5"
trained=$(date +%s)
echo "generation $((generated - start)) s, training $((trained - generated)) s"

"$bin/handtrack-bench" reinit --model "$model" --data "$work/val10k.h5" \
  --csv "${model%.h5}_bench.csv"
