#!/usr/bin/env python3
"""Checks that handtrack-track outputs (JSON lines) hold the same poses.

usage: same_track_poses.py REFERENCE.jsonl OTHER.jsonl...
Prints "same poses: N frames in K outputs" and exits 0 when every OTHER has
exactly the reference's poses (bit for bit, as JSON numbers), else names the
first output and frame that differ and exits 1.
"""
import json
import sys


def poses(path):
    with open(path) as f:
        return [json.loads(line)["pose"] for line in f if line.strip()]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    reference = poses(sys.argv[1])
    for other in sys.argv[2:]:
        p = poses(other)
        if len(p) != len(reference):
            sys.exit(f"{other}: {len(p)} frames, {sys.argv[1]} has {len(reference)}")
        for i, (a, b) in enumerate(zip(reference, p)):
            if a != b:
                sys.exit(f"{other}: frame {i} differs from {sys.argv[1]}")
    print(f"same poses: {len(reference)} frames in {len(sys.argv) - 2} outputs")


if __name__ == "__main__":
    main()
