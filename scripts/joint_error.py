#!/usr/bin/env python3
"""Mean joint error of handtrack-track output against a ground truth.

Usage: joint_error.py POSES.jsonl GROUND_TRUTH.jsonl [--good METRES]

Both files hold one JSON object per line with "joints" (21 x 3, metres);
tracked lines are matched to ground-truth lines by their "id" (the frame
file's stem, e.g. 000012) or, failing that, their "frame" index. Frames
without a tracked pose count as failures. Prints the mean joint error over
frames with a pose, the share of all frames under --good (default 0.03 m)
and the frames lost. Exits non-zero on unreadable or mismatched files.
"""
import json
import math
import sys


def read_jsonl(path):
    try:
        with open(path) as f:
            return [json.loads(line) for line in f if line.strip()]
    except (OSError, ValueError) as e:
        sys.exit(f"error: {path}: {e}")


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("--")]
    good = 0.03
    if "--good" in argv:
        good = float(argv[argv.index("--good") + 1])
        args.remove(argv[argv.index("--good") + 1])
    if len(args) != 2:
        sys.exit(__doc__)
    tracked, truth = read_jsonl(args[0]), read_jsonl(args[1])
    by_frame = {int(t["frame"]): t for t in truth}
    errors, lost, missing = [], 0, 0
    for r in tracked:
        key = int(r["id"]) if str(r.get("id", "")).isdigit() else int(r["frame"])
        t = by_frame.get(key)
        if t is None:
            sys.exit(f"error: {args[1]}: no ground truth for frame {key}")
        lost += bool(r.get("lost"))
        if r.get("joints") is None:
            missing += 1
            continue
        a, b = r["joints"], t["joints"]
        if len(a) != len(b):
            sys.exit(f"error: frame {key}: {len(a)} joints against {len(b)}")
        errors.append(sum(math.dist(p, q) for p, q in zip(a, b)) / len(a))
    n = len(tracked)
    if n == 0:
        sys.exit(f"error: {args[0]}: no frames")
    mean = sum(errors) / len(errors) if errors else float("nan")
    under = sum(e < good for e in errors)
    print(f"{n} frames: mean joint error {mean * 1e3:.1f} mm over {len(errors)} "
          f"frames with a pose; {100.0 * under / n:.1f}% under "
          f"{good * 1e3:.0f} mm; {lost} lost, {missing} without a pose")


if __name__ == "__main__":
    main(sys.argv)
