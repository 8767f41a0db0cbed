#!/usr/bin/env bash
# Installs the build into a fresh prefix, builds examples/embed against the
# installed CMake package, and checks that the installed tool (finding its
# data under the prefix, without HANDTRACK_DATA_DIR) and the example track
# a sequence to the same poses (issue 20, docs/embedding.md).
#   run.sh BUILD_DIR SOURCE_DIR WORK SEQUENCE
set -euo pipefail
build="$1" src="$2" work="$3" seq="$4"
rm -rf "$work" && mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for f in lib/cmake/handtrack/handtrackConfig.cmake bin/handtrack-track \
    share/handtrack/models/reinit/default.h5 share/handtrack/configs/cameras/kinect_v2.yaml \
    include/handtrack/track/tracker.h; do
  [ -e "$prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
cmake -S "$src/examples/embed" -B "$work/embed" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/embed_configure.log"
cmake --build "$work/embed" -j2 > "$work/embed_build.log"
unset HANDTRACK_DATA_DIR
"$prefix/bin/handtrack-track" --input "$seq" --particles 32 --generations 9 \
  --backend cpu --quiet --out "$work/tool.jsonl" > /dev/null
grep -q "\"model\": \"$prefix/share/handtrack/models/reinit/default.h5\"" \
  "$work/tool.config.json" || { echo "FAIL: the installed tool did not use its prefix's model"; exit 1; }
"$work/embed/track_folder" "$seq" kinect_v2 32 9 > "$work/embed.txt"
/usr/bin/python3 - "$work/tool.jsonl" "$work/embed.txt" <<'PY'
import json, sys
tool = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
embed = [l.split() for l in open(sys.argv[2]) if l.strip()]
assert len(tool) == len(embed), (len(tool), len(embed))
for t, e in zip(tool, embed):
    pose = [float(v) for v in e[3:]]
    if t["pose"] != pose or t["lost"] != bool(int(e[1])):
        sys.exit(f"FAIL: frame {e[0]} differs between handtrack-track and the example")
print(f"installed package: examples/embed tracks {len(tool)} frames as handtrack-track does")
PY
# handtrack::toolchain links too (generation, training, evaluation).
mkdir -p "$work/toolchain_src"
cat > "$work/toolchain_src/CMakeLists.txt" <<'CM'
cmake_minimum_required(VERSION 3.22)
project(toolchain_check LANGUAGES CXX)
find_package(handtrack 0.1 REQUIRED)
add_executable(check check.cc)
target_link_libraries(check PRIVATE handtrack::toolchain)
CM
cat > "$work/toolchain_src/check.cc" <<'CC'
#include <cstdio>
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/io/config_io.h"
int main() {
  handtrack::FingerpaintOptions options;
  options.frames = 0;
  std::printf("toolchain: %s, %zu proto-poses\n", options.Validate().c_str(),
              handtrack::DefaultProtoPoses().size());
}
CC
cmake -S "$work/toolchain_src" -B "$work/toolchain" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/toolchain_configure.log"
cmake --build "$work/toolchain" > "$work/toolchain_build.log"
"$work/toolchain/check"

# The installed Python module finds the prefix's data.
py="$prefix/lib/python3/dist-packages"
if [ -d "$py/handtrack" ]; then
  got="$(PYTHONPATH="$py" /usr/bin/python3 -c 'import handtrack; print(handtrack.data_dir())')"
  [ "$got" = "$prefix/share/handtrack" ] || { echo "FAIL: installed module's data: $got"; exit 1; }
  echo "installed Python module: data in $got"
fi
