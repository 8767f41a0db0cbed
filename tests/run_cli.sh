#!/usr/bin/env bash
# End-to-end check of a CLI tool: run_cli.sh EXPECT REGEX WORKDIR -- CMD...
#   EXPECT: "ok" (exit 0) or "fail" (non-zero exit, "error:" on stderr)
#   REGEX:  must match the combined output (extended regex; "" = anything)
#   WORKDIR: emptied first; a failing command must leave it empty.
set -u
expect="$1"; regex="$2"; workdir="$3"; shift 4
rm -rf "$workdir" && mkdir -p "$workdir"
output="$("$@" 2>&1)"; rc=$?
echo "$output"
if [ "$expect" = ok ] && [ $rc -ne 0 ]; then echo "FAIL: exit $rc, expected 0"; exit 1; fi
if [ "$expect" = fail ]; then
  if [ $rc -eq 0 ]; then echo "FAIL: exit 0, expected failure"; exit 1; fi
  echo "$output" | grep -q '^error: ' || { echo "FAIL: no 'error:' line"; exit 1; }
  if [ -n "$(ls -A "$workdir")" ]; then echo "FAIL: partial output left in $workdir:"; ls -A "$workdir"; exit 1; fi
fi
if [ -n "$regex" ] && ! echo "$output" | grep -Eq -- "$regex"; then
  echo "FAIL: output does not match /$regex/"; exit 1
fi
echo "PASS"
