#!/usr/bin/env python3
"""Exits 0 when handtrack-track JSON-lines outputs hold the same frames.

Usage: same_poses.py A.jsonl B.jsonl [C.jsonl ...] [--ignore KEY ...]

Every line of each of B, C, ... must agree with A's except its
"timings_ms" (run times) and the keys given with --ignore (e.g. "id",
when the frames were read from files of other names). Prints
"same poses: N frames" (with "in K outputs" for more than one) or the
first difference.
"""
import json
import sys


def frames(path, ignore):
    with open(path) as f:
        out = [json.loads(line) for line in f if line.strip()]
    for frame in out:
        for key in ignore:
            frame.pop(key, None)
    return out


def main(argv):
    args, ignore = [], ["timings_ms"]
    i = 1
    while i < len(argv):
        if argv[i] == "--ignore" and i + 1 < len(argv):
            ignore.append(argv[i + 1])
            i += 2
        else:
            args.append(argv[i])
            i += 1
    if len(args) < 2:
        sys.exit(__doc__)
    a = frames(args[0], ignore)
    for other in args[1:]:
        b = frames(other, ignore)
        if len(a) != len(b):
            sys.exit(f"error: {len(a)} frames in {args[0]}, {len(b)} in {other}")
        for k, (x, y) in enumerate(zip(a, b)):
            if x != y:
                sys.exit(f"error: frame {k} of {other} differs:\n  {x}\n  {y}")
    more = f" in {len(args) - 1} outputs" if len(args) > 2 else ""
    print(f"same poses: {len(a)} frames{more}")


if __name__ == "__main__":
    main(sys.argv)
