#!/usr/bin/env bash
# Fault tests of the tools (issue 14, docs/reliability.md): bad labels, a
# full disk, kill -9, read-only targets, input = output, existing folders,
# leftovers, bounded memory and misleading messages.
#   faults.sh CASE
# Environment: BIN (the tools' folder), WORK (emptied first), RI (the
# reinitializer fixture: train.h5, val.h5, frames.h5, l1.h5), HANDTRACK_DATA_DIR.
set -u
case_name="$1"
W="$WORK/$case_name"
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
PY=/usr/bin/python3
FAILED=0

fail() { echo "FAIL: $*"; FAILED=1; }

# run_fail REGEX CMD...: the command must exit non-zero without a crash,
# print an "error:" line, and match REGEX.
run_fail() {
  local regex="$1"; shift
  local out rc
  out="$("$@" 2>&1)"; rc=$?
  echo "$ $*"; echo "$out" | tail -n 5
  if [ $rc -eq 0 ]; then fail "exit 0, expected failure"; return; fi
  if [ $rc -ge 128 ]; then fail "crashed with signal $((rc - 128))"; return; fi
  echo "$out" | grep -q '^error: ' || fail "no 'error:' line"
  echo "$out" | grep -Eq -- "$regex" || fail "output does not match /$regex/"
}

run_ok() {
  local out rc
  out="$("$@" 2>&1)"; rc=$?
  echo "$ $*"; echo "$out" | tail -n 3
  [ $rc -eq 0 ] || fail "exit $rc, expected 0"
}

# Disk full: files larger than KB kilobytes cannot be written, and SIGXFSZ
# is ignored, so writes fail with EFBIG as on a full disk.
disk_full() {
  local kb="$1"; shift
  bash -c 'trap "" XFSZ; ulimit -f '"$kb"'; exec "$@"' _ "$@"
}

absent() { for p in "$@"; do [ -e "$p" ] && fail "$p exists"; done; return 0; }
# No handtrack temporary (".NAME.tmpPID@HOST_N") left in the folder.
no_temporaries() {
  local left
  left="$(find "${1:-.}" -name '.*.tmp*@*' -o -name '.staged_*' 2>/dev/null)"
  [ -z "$left" ] || fail "temporaries left: $left"
}
checksum() { md5sum "$1" | cut -d' ' -f1; }
# Waits up to 10 s for a hidden temporary .NAME.tmp* of output NAME.
wait_for_temporary() {
  for _ in $(seq 100); do
    ls -A | grep -q "^\.$1\.tmp" && return 0
    sleep 0.1
  done
  return 0
}

# A copy of the fixture's training set with one label set to VALUE.
bad_label_set() {
  cp "$RI/train.h5" "$2"
  $PY -c "import h5py,sys; f=h5py.File(sys.argv[1],'r+'); f['$1'][3]=int(sys.argv[2])" "$2" "$3"
}

case "$case_name" in
  # 1. Labels used as indices are range-checked.
  bad_proto_pose_layer2)
    bad_label_set proto_pose huge.h5 1073741824
    bad_label_set proto_pose negative.h5 -7
    run_fail "huge.h5.*proto_pose 1073741824 out of range" \
      "$BIN/handtrack-train" --stage layer2 --bins 0-3 --width 8 --depth 4 \
      --data huge.h5 --quiet --output l2.h5
    run_fail "negative.h5.*proto_pose -7 out of range" \
      "$BIN/handtrack-train" --stage layer2 --bins 0-3 --width 8 --depth 4 \
      --data negative.h5 --quiet --output l2.h5
    absent l2.h5 ;;
  bad_rotation_bin_bench)
    bad_label_set rotation_bin bins.h5 500
    run_fail "bins.h5.*rotation_bin 500 out of range" \
      "$BIN/handtrack-bench" reinit --model "$RI/l1.h5" --data bins.h5 ;;

  # 2. A failed write is an error, never success, a crash or a file.
  disk_full_train_layer1)
    disk_full 40 "$BIN/handtrack-train" --stage layer1 --ferns 10 --bits 6 \
      --data "$RI/train.h5" --quiet -o r.h5 > log 2>&1; rc=$?
    cat log
    [ $rc -eq 1 ] || fail "exit $rc, expected 1"
    grep -q "error: cannot write reinitializer r.h5: File too large" log ||
      fail "no clear error"
    grep -q "trained in" log && fail "printed its success line"
    absent r.h5; no_temporaries ;;
  disk_full_train_bundle)
    run_ok "$BIN/handtrack-train" --stage layer2 --bins 0-127 --width 8 \
      --depth 4 --data "$RI/train.h5" --quiet -o l2.h5
    run_ok "$BIN/handtrack-train" --stage segmenter --data "$RI/frames.h5" \
      --trees 1 --depth 4 --quiet -o seg.h5
    run_fail "cannot write reinitializer m.h5: File too large" \
      disk_full 100 "$BIN/handtrack-train" --stage bundle -o m.h5 seg.h5 \
      "$RI/l1.h5" l2.h5
    absent m.h5; no_temporaries ;;
  disk_full_track_hdf5)
    run_fail "cannot write .*x.h5: File too large" \
      disk_full 10 "$BIN/handtrack-track" --input "$RI/frames.h5" \
      --particles 8 --generations 2 --backend cpu --quiet --format hdf5 \
      --start-pose "$HANDTRACK_DATA_DIR/configs/poses/demo.json" -o x.h5
    absent x.h5 x.config.json; no_temporaries ;;
  disk_full_render)
    run_fail "File too large" disk_full 40 "$BIN/handtrack-render" \
      --pose "$HANDTRACK_DATA_DIR/configs/poses/demo.json" --backend cpu \
      --output-dir out
    absent out; no_temporaries ;;
  disk_full_make_benchmark)
    run_fail "cannot write" disk_full 20 "$BIN/handtrack-make-benchmark" \
      synthetic --count 8 --quiet -o bench
    absent bench; no_temporaries ;;
  disk_full_generate_resume)
    # A fresh run that fails on its first segment leaves nothing; one that
    # fails later (here: joining its 75 kB segments into the 280 kB set)
    # keeps its finished segments, and so does a failed resume; the resumed
    # run then equals an uninterrupted one.
    gen=("$BIN/handtrack-generate" --count 200 --batch 32 --roi-size 32 --quiet)
    run_ok "${gen[@]}" -o whole.h5
    run_fail "cannot write training set" disk_full 20 "${gen[@]}" -o g.h5
    absent g.h5 g.h5.partial g.json
    run_fail "kept g.h5.partial \(200 of 200 samples\).*--resume" \
      disk_full 150 "${gen[@]}" -o g.h5
    [ -d g.h5.partial ] || fail "the .partial is gone"
    before="$(ls g.h5.partial | sort | md5sum)"
    run_fail "kept g.h5.partial" disk_full 150 "${gen[@]}" -o g.h5 --resume
    [ "$(ls g.h5.partial | sort | md5sum)" = "$before" ] ||
      fail "the failed resume changed the .partial"
    run_fail "pass --resume" "${gen[@]}" -o g.h5
    run_ok "${gen[@]}" -o g.h5 --resume
    absent g.h5.partial; no_temporaries
    $PY - <<'EOF' || fail "resumed set differs from the uninterrupted one"
import h5py, numpy as np
a, b = h5py.File("whole.h5", "r"), h5py.File("g.h5", "r")
for k in ["depth", "labels", "pose", "rotation_bin", "proto_pose"]:
    assert np.array_equal(a[k][:], b[k][:]), k
print("resumed == uninterrupted")
EOF
    ;;
  damaged_partial_kept)
    gen=("$BIN/handtrack-generate" --count 96 --batch 32 --roi-size 32 --quiet)
    run_fail "kept" disk_full 120 "${gen[@]}" -o g.h5
    first="$(ls g.h5.partial/segment_*.h5 | head -1)"
    head -c 1000 "$first" > cut && mv cut "$first"
    run_fail "segment .*segment_000000000000.h5.*kept" "${gen[@]}" -o g.h5 --resume
    [ -f "$first" ] || fail "the damaged segment was removed" ;;

  # 3. No data loss.
  convert_faults)
    # A full disk, the input as output, a folder it did not write.
    "$BIN/handtrack-make-benchmark" fingerpaint --frames 2 \
      --subjects adult_medium --quiet -o fp > /dev/null || fail "fixture"
    seq=fp/adult_medium/combined
    run_fail "File too large|cannot write" disk_full 20 \
      "$BIN/handtrack-convert" --from handtrack --to msra -i "$seq" -o msra --quiet
    absent msra; no_temporaries
    before="$(checksum "$seq/ground_truth.jsonl")"
    run_fail "is an input of this run|exists" "$BIN/handtrack-convert" \
      --from handtrack --to handtrack -i "$seq" -o "$seq" --overwrite --quiet
    [ "$(checksum "$seq/ground_truth.jsonl")" = "$before" ] || fail "input changed"
    mkdir mine && echo precious > mine/notes.txt
    run_fail "mine" "$BIN/handtrack-convert" --from handtrack --to icvl \
      -i "$seq" -o mine --overwrite --quiet
    [ "$(cat mine/notes.txt)" = precious ] || fail "mine/notes.txt changed"
    no_temporaries ;;
  make_benchmark_existing_dir)
    mkdir bench && echo precious > bench/notes.txt
    run_fail "bench exists.*--overwrite" "$BIN/handtrack-make-benchmark" \
      synthetic --count 4 --quiet -o bench
    run_fail "not written by a handtrack tool" \
      "$BIN/handtrack-make-benchmark" synthetic --count 4 --quiet -o bench \
      --overwrite
    [ "$(cat bench/notes.txt)" = precious ] || fail "user file touched"
    echo data > afile
    run_fail "a file of that name exists" "$BIN/handtrack-make-benchmark" \
      fingerpaint --frames 2 --subjects child --quiet -o afile --overwrite
    [ "$(cat afile)" = data ] || fail "user file replaced"
    # Its own folder is replaced with --overwrite; a user's file in it stops that.
    run_ok "$BIN/handtrack-make-benchmark" synthetic --count 4 --quiet -o own
    run_ok "$BIN/handtrack-make-benchmark" synthetic --count 6 --quiet -o own \
      --overwrite
    grep -q '"count": 6' own/manifest.json || fail "not replaced"
    echo mine > own/extra.txt
    run_fail "holds extra.txt" "$BIN/handtrack-make-benchmark" synthetic \
      --count 4 --quiet -o own --overwrite
    [ -f own/extra.txt ] || fail "user file removed"
    no_temporaries ;;
  track_overlay_over_file)
    echo data > overlay.png
    run_fail "a file of that name exists" "$BIN/handtrack-track" \
      --input "$RI/frames.h5" --quiet -o p.jsonl --overlay overlay.png
    [ "$(cat overlay.png)" = data ] || fail "user file replaced"
    absent p.jsonl p.config.json; no_temporaries ;;
  input_is_output)
    cp "$RI/train.h5" t.h5 && sum="$(checksum t.h5)"
    run_fail "refusing to write t.h5: it is an input" "$BIN/handtrack-train" \
      --stage layer1 --ferns 2 --bits 4 -d t.h5 -o t.h5 --quiet
    [ "$(checksum t.h5)" = "$sum" ] || fail "input changed"
    cp "$RI/frames.h5" f.h5 && sum="$(checksum f.h5)"
    run_fail "refusing to write .*f.h5: it is an input" "$BIN/handtrack-track" \
      -i f.h5 -o ./f.h5 --quiet
    [ "$(checksum f.h5)" = "$sum" ] || fail "input changed"
    cp "$HANDTRACK_DATA_DIR/configs/poses/demo.json" p.json
    run_fail "it is an input" "$BIN/handtrack-track" -i f.h5 -o p.json \
      --start-pose p.json --quiet
    run_fail "it is an input" "$BIN/handtrack-render" --pose p.json \
      --output-dir . --name p --sheet p.json
    cmp -s p.json "$HANDTRACK_DATA_DIR/configs/poses/demo.json" || fail "pose changed"
    cp "$RI/l1.h5" part.h5 && sum="$(checksum part.h5)"
    run_fail "it is an input" "$BIN/handtrack-train" --stage bundle \
      -o part.h5 part.h5
    [ "$(checksum part.h5)" = "$sum" ] || fail "input changed" ;;

  # 4. Leftovers.
  render_bad_sheet_columns)
    run_fail "--sheet-columns must be >= 1" "$BIN/handtrack-render" \
      --pose "$HANDTRACK_DATA_DIR/configs/poses/demo.json" --sheet s.png \
      --sheet-columns 0 --output-dir out
    absent out s.png; no_temporaries ;;
  track_out_is_directory)
    mkdir adir
    run_fail "cannot write adir: it is a directory" "$BIN/handtrack-track" \
      --input "$RI/frames.h5" --quiet -o adir
    absent adir.config.json; no_temporaries ;;
  kill_leaves_nothing_for_good)
    # A killed run's temporaries are removed by the next run beside them.
    "$BIN/handtrack-make-benchmark" synthetic --count 20000 --quiet -o bench &
    pid=$!
    wait_for_temporary bench
    sleep 1; kill -9 $pid; wait $pid 2>/dev/null
    ls -A | grep -q '^\.bench\.tmp' || fail "no temporary to clean (run too fast?)"
    absent bench
    run_ok "$BIN/handtrack-make-benchmark" synthetic --count 4 --quiet -o other
    no_temporaries
    # SIGTERM: the process removes its own temporaries.
    "$BIN/handtrack-make-benchmark" synthetic --count 20000 --quiet -o bench2 &
    pid=$!
    wait_for_temporary bench2
    sleep 0.5; kill -TERM $pid; wait $pid 2>/dev/null
    absent bench2
    # Worker threads may still write while the handler removes; whatever
    # they add is a dead process's temporary to the next run.
    run_ok "$BIN/handtrack-make-benchmark" synthetic --count 4 --quiet -o third
    no_temporaries ;;
  kill_generate_resumes)
    gen=("$BIN/handtrack-generate" --count 256 --batch 16 --roi-size 32 --quiet)
    "${gen[@]}" -o g.h5 & pid=$!
    for _ in $(seq 200); do
      [ -n "$(ls g.h5.partial 2>/dev/null | grep segment_ | head -2 | tail -1)" ] && break
      sleep 0.1
    done
    kill -9 $pid; wait $pid 2>/dev/null
    [ -d g.h5.partial ] || fail "no .partial after kill -9"
    absent g.h5
    run_ok "${gen[@]}" -o g.h5 --resume
    run_ok "${gen[@]}" -o whole.h5
    absent g.h5.partial; no_temporaries
    $PY - <<'EOF' || fail "resumed set differs"
import h5py, numpy as np
a, b = h5py.File("whole.h5", "r"), h5py.File("g.h5", "r")
for k in ["depth", "labels", "pose"]:
    assert np.array_equal(a[k][:], b[k][:]), k
print("resumed after kill -9 == uninterrupted")
EOF
    ;;

  read_only_targets)
    # A folder that takes no files: chmod 555 (root ignores that, so as
    # root /proc, which refuses new files to everyone).
    if [ "$(id -u)" = 0 ]; then ro=/proc/handtrack_ro; else
      mkdir ro && chmod 555 ro && ro=ro; fi
    run_fail "cannot (write|create)" "$BIN/handtrack-generate" --count 4 \
      --roi-size 16 --quiet -o "$ro/t.h5"
    run_fail "cannot (write|create)" "$BIN/handtrack-train" --stage layer1 \
      --ferns 2 --bits 4 -d "$RI/train.h5" --quiet -o "$ro/m.h5"
    run_fail "cannot (write|create)" "$BIN/handtrack-track" \
      --input "$RI/frames.h5" --quiet -o "$ro/p.jsonl"
    run_fail "cannot (write|create)" "$BIN/handtrack-render" \
      --pose "$HANDTRACK_DATA_DIR/configs/poses/demo.json" --output-dir "$ro/r"
    run_fail "cannot (write|create)" "$BIN/handtrack-make-benchmark" \
      synthetic --count 4 --quiet -o "$ro/b"
    [ "$ro" = ro ] && chmod 755 ro
    no_temporaries ;;
  kill_track_train_render)
    # kill -9 mid-run leaves no output; the next run removes the temporaries.
    poses="$($PY -c "import json; print(json.dumps({'format': 'handtrack.pose', 'version': 1, 'poses': [{'translation_z': 0.5 + 0.001 * i} for i in range(400)]}))")"
    echo "$poses" > many.json
    # start_kill SECONDS OUTPUT... -- CMD...: run, kill -9 after SECONDS;
    # a run the kill ended (status 137) must have left no OUTPUT.
    start_kill() {
      local t="$1"; shift
      local outs=()
      while [ "$1" != -- ]; do outs+=("$1"); shift; done; shift
      "$@" > /dev/null 2>&1 & local pid=$!
      sleep "$t"; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
      if [ $? -eq 137 ]; then absent "${outs[@]}"; else
        echo "note: $1 finished before the kill"; fi
    }
    start_kill 2 r -- "$BIN/handtrack-render" --pose many.json --backend cpu \
      --quiet --output-dir r
    start_kill 2 p.jsonl p.config.json ov -- "$BIN/handtrack-track" \
      --input "$RI/frames.h5" --quiet --backend cpu -o p.jsonl --overlay ov
    # The training takes about 0.8 s here: a kill at 1 s landed after its
    # rename now and then (status 137 with m.h5 complete), so it comes at
    # 0.4 s, well inside the run.
    start_kill 0.4 m.h5 -- "$BIN/handtrack-train" --stage layer2 --bins 0-127 \
      --width 16 --depth 8 -d "$RI/train.h5" --quiet -o m.h5
    rm -f m.h5
    run_ok "$BIN/handtrack-train" --stage layer1 --ferns 2 --bits 4 \
      -d "$RI/train.h5" --quiet -o m.h5
    run_ok "$BIN/handtrack-render" --pose "$HANDTRACK_DATA_DIR/configs/poses/demo.json" \
      --backend cpu --output-dir r
    no_temporaries ;;

  # 5. Bounded memory and time.
  render_memory_bounded)
    # Peak memory of 32 and of 320 full-frame poses: the same chunked work.
    $PY - > many.json <<'EOF'
import json
print(json.dumps({"format": "handtrack.pose", "version": 1,
  "poses": [{"translation_z": 0.5 + 0.001 * i} for i in range(320)]}))
EOF
    $PY -c "import json; d=json.load(open('many.json')); d['poses']=d['poses'][:32]; json.dump(d, open('few.json','w'))"
    # Under ASan, freed memory waits in a quarantine: keep it out of the sum.
    [ -n "${ASAN_OPTIONS:-}" ] && export ASAN_OPTIONS="$ASAN_OPTIONS:quarantine_size_mb=0"
    /usr/bin/time -f "%M" -o few.rss "$BIN/handtrack-render" --pose few.json \
      --backend cpu --quiet --output-dir few > /dev/null || fail "few failed"
    /usr/bin/time -f "%M" -o many.rss "$BIN/handtrack-render" --pose many.json \
      --backend cpu --quiet --output-dir many > /dev/null || fail "many failed"
    few=$(tail -1 few.rss); many=$(tail -1 many.rss)
    echo "peak RSS: 32 poses ${few} kB, 320 poses ${many} kB"
    # Unchunked, 288 more frames would add 288 * 512 * 424 * 5 B = 300 MB.
    [ "$many" -lt $((few + 60000)) ] || fail "memory grows with the poses"
    [ "$(ls many | grep -c '_colour.png')" = 320 ] || fail "not every pose written" ;;
  huge_counts_refused)
    run_fail "--count must be at most 10000000" "$BIN/handtrack-sample-poses" \
      -n 100000000 -o p.json
    run_fail "--test-pixels must be in \[0, 65536\]" "$BIN/handtrack-bench" \
      reinit --model "$RI/l1.h5" --data "$RI/val.h5" --test-pixels 1000000000
    sed 's/^scale: .*/scale: 1000/' "$HANDTRACK_DATA_DIR/configs/hands/adult_medium.yaml" > big.yaml
    grep -q '^scale: 1000' big.yaml || echo "scale: 1000" >> big.yaml
    run_fail "scale must be in \[0.25, 4\]" "$BIN/handtrack-mesh" \
      --shape big.yaml -o big.glb
    run_fail "roi_size must be in \[4, 512\]" "$BIN/handtrack-generate" \
      --count 4 --roi-size 100000 -o t.h5
    absent p.json big.glb t.h5 ;;

  # 6. Clear messages.
  messages)
    mkdir adir
    run_fail "adir is a directory, not a file" "$BIN/handtrack-render" \
      --pose adir --output-dir out
    run_fail "adir.*directory" "$BIN/handtrack-train" --stage layer1 -d adir \
      -o m.h5
    run_fail "--video .*cannot write in /proc" "$BIN/handtrack-track" \
      --input "$RI/frames.h5" --quiet -o p.jsonl --video /proc/handtrack/v.mp4
    run_ok "$BIN/handtrack-generate" --count 0 --roi-size 16 --quiet -o empty.h5
    run_fail "empty.h5: holds no samples" "$BIN/handtrack-train" \
      --stage layer1 -d empty.h5 -o m.h5
    run_fail "--count must be >= 1, got -1" "$BIN/handtrack-bench" segmenter \
      --model "$HANDTRACK_DATA_DIR/models/reinit/default.h5" \
      --data "$RI/frames.h5" --count -1
    echo x > afile
    run_fail "--csv afile/x/a.csv: cannot create it, .*afile is not a directory" \
      "$BIN/handtrack-bench" track --frames 4 --csv afile/x/a.csv
    absent m.h5 p.jsonl out ;;
  *) echo "unknown case $case_name"; exit 2 ;;
esac
[ $FAILED -eq 0 ] && echo PASS
exit $FAILED
