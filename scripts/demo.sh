#!/usr/bin/env bash
# Set-up, build, then the main job on shipped defaults: build the default
# hand mesh and render the demo poses (depth EXR/PNG, false colour, labels)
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
echo "demo: outputs in $out (demo_*_colour.png and demo_*_labels_colour.png to look at)"
