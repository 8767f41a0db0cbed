#!/usr/bin/env python3
"""Tests the Python module against handtrack-track (issue 20).

Usage: test_module.py SEQUENCE_DIR TOOL.jsonl
TOOL.jsonl: handtrack-track on SEQUENCE_DIR with --particles 32
--generations 9 --backend cpu. Prints "python module ok: N frames" or fails.
"""
import glob
import json
import os
import sys
import threading

import numpy as np

import handtrack


def track_all(frames, out):
    tracker = handtrack.Tracker(particles=32, generations=9, backend="cpu")
    out.extend(tracker.track(f) for f in frames)


def main():
    seq, tool_path = sys.argv[1], sys.argv[2]
    files = sorted(glob.glob(os.path.join(seq, "depth", "*.png")))
    frames = [handtrack.read_depth(f) for f in files]
    tool = [json.loads(line) for line in open(tool_path) if line.strip()]
    assert len(tool) == len(frames), (len(tool), len(frames))

    # The same poses as handtrack-track, bit for bit.
    results = []
    track_all(frames, results)
    for i, (r, t) in enumerate(zip(results, tool)):
        assert r.lost == t["lost"], (i, r.lost, t["lost"])
        assert r.pose.tolist() == t["pose"], f"frame {i}: pose differs"
        assert r.joints.shape == (21, 3)
        assert r.joints.tolist() == t["joints"], f"frame {i}: joints differ"
        assert set(r.timings_ms) == {"roi", "reinit", "fit", "total"}

    # A second tracker on another thread gives the same results.
    other = []
    thread = threading.Thread(target=track_all, args=(frames, other))
    thread.start()
    thread.join()
    assert [r.pose.tolist() for r in other] == [r.pose.tolist() for r in results]

    # Bad frames: an exception or a lost result with a reason, never a crash.
    tracker = handtrack.Tracker(particles=32, generations=9, backend="cpu")
    for bad, error in [(frames[0].astype(np.float64), TypeError),
                       (frames[0].astype(np.uint16), TypeError),
                       (frames[0][None], ValueError),
                       (frames[0][0], ValueError)]:
        try:
            tracker.track(bad)
            sys.exit(f"no {error.__name__} for a {bad.dtype} {bad.shape} frame")
        except error:
            pass
    nan = np.full_like(frames[0], np.nan)
    r = tracker.track(nan)
    assert r.lost and r.reason, (r.lost, r.reason)
    r = tracker.track(np.full((10, 12), 0.5, np.float32))
    assert r.lost and "10" in r.reason, r.reason
    # A non-contiguous view is read correctly (copied once, in C order).
    r = handtrack.Tracker(particles=32, generations=9, backend="cpu").track(
        np.asfortranarray(frames[0]))
    assert r.pose.tolist() == tool[0]["pose"]
    try:
        handtrack.Tracker(hand="octopus")
        sys.exit("no handtrack.Error for an unknown hand")
    except handtrack.Error as e:
        assert "octopus" in str(e), str(e)
    try:
        handtrack.Tracker(partciles=3)
        sys.exit("no TypeError for an unknown option")
    except TypeError:
        pass

    # render_depth: the tracked pose's depth covers the hand.
    hand = handtrack.HandModel("adult_medium")
    camera = handtrack.Camera("kinect_v2")
    depth = hand.render_depth(results[0].pose, camera)
    assert depth.shape == (camera.height, camera.width) and depth.dtype == np.float32
    covered = depth < 10
    assert covered.sum() > 500, covered.sum()
    both = covered & (frames[0] < 10)
    assert np.median(np.abs(depth[both] - frames[0][both])) < 0.03
    print(f"python module ok: {len(frames)} frames")


if __name__ == "__main__":
    main()
