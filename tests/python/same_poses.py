#!/usr/bin/env python3
"""Exits 0 when two handtrack-track JSON-lines outputs hold the same frames.

Usage: same_poses.py A.jsonl B.jsonl

Every line must agree except its "timings_ms" (run times). Prints
"same poses: N frames" or the first difference.
"""
import json
import sys


def frames(path):
    with open(path) as f:
        out = [json.loads(line) for line in f if line.strip()]
    for frame in out:
        frame.pop("timings_ms", None)
    return out


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    a, b = frames(argv[1]), frames(argv[2])
    if len(a) != len(b):
        sys.exit(f"error: {len(a)} frames in {argv[1]}, {len(b)} in {argv[2]}")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            sys.exit(f"error: frame {i} differs:\n  {x}\n  {y}")
    print(f"same poses: {len(a)} frames")


if __name__ == "__main__":
    main(sys.argv)
