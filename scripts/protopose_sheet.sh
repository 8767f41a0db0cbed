#!/usr/bin/env bash
# Renders a contact sheet of samples of each proto-pose (one row of 8 each,
# in id order) into docs/protoposes_sheet.png. Needs a build (scripts/build.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${BUILD_DIR:-$root/build}/bin"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
files=()
for p in open flat closed pointing half_open pinching; do
  "$bin/handtrack-sample-poses" --protopose "$p" --count 8 --seed 1 --output "$work/$p.json" >/dev/null
  files+=("$work/$p.json")
done
python3 - "$work/all.json" "${files[@]}" <<'PY'
import json, sys
poses = [p for f in sys.argv[2:] for p in json.load(open(f))["poses"]]
json.dump({"format": "handtrack.pose", "version": 1, "poses": poses}, open(sys.argv[1], "w"))
PY
"$bin/handtrack-render" --pose "$work/all.json" --backend cpu --output-dir "$work/render" \
  --sheet "$root/docs/protoposes_sheet.png" --sheet-columns 8 --sheet-cell 96 >/dev/null
echo "wrote $root/docs/protoposes_sheet.png"
