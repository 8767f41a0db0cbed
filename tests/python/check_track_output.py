"""Reads handtrack-track output (JSON lines, or HDF5 with h5py) and checks its
documented schema (docs/tracking.md).
Usage: check_track_output.py FILE FRAMES [LOST_INDEX REASON_PART] [--joints N]
With LOST_INDEX, that record must be lost, without a pose, and its reason
must contain REASON_PART. --joints: the joints per frame (default 21; a
dataset convention's count with handtrack-track --joints)."""
import json
import sys

joint_count = 21
if "--joints" in sys.argv:
    k = sys.argv.index("--joints")
    joint_count = int(sys.argv[k + 1])
    del sys.argv[k:k + 2]
path, frames = sys.argv[1], int(sys.argv[2])
lost_index = int(sys.argv[3]) if len(sys.argv) > 3 else None
reason_part = sys.argv[4] if len(sys.argv) > 4 else ""

if path.endswith(".jsonl"):
    with open(path) as f:
        records = [json.loads(line) for line in f]
    assert len(records) == frames, (len(records), frames)
    keys = ["frame", "id", "lost", "hand_found", "reason", "pose", "joints",
            "energy", "confidence", "roi", "timings_ms"]
    for i, r in enumerate(records):
        assert list(r.keys()) == keys, list(r.keys())
        assert set(r["timings_ms"]) == {"roi", "reinit", "fit", "refine", "total"}
        if r["pose"] is not None:
            assert len(r["pose"]) == 74 and len(r["joints"]) == joint_count
            assert all(len(j) == 3 for j in r["joints"])
            assert 0.0 <= r["confidence"] <= 1.0
        if not r["lost"]:
            assert r["hand_found"] and r["pose"] is not None and r["reason"] == ""
        else:
            assert r["reason"], r
    if lost_index is not None:
        r = records[lost_index]
        assert r["lost"] and r["pose"] is None, r
        assert reason_part in r["reason"], r["reason"]
    lost = sum(r["lost"] for r in records)
else:
    import h5py
    import numpy as np

    f = h5py.File(path, "r")
    assert f.attrs["format"] == "handtrack.track", f.attrs["format"]
    assert int(f.attrs["version"]) == 1
    assert len(f.attrs["pose_names"].split(",")) == 74
    json.loads(f.attrs["config"])
    expected = {
        "frame": ((frames,), np.int64),
        "lost": ((frames,), np.uint8),
        "hand_found": ((frames,), np.uint8),
        "pose": ((frames, 74), np.float64),
        "joints": ((frames, joint_count, 3), np.float64),
        "energy": ((frames,), np.float64),
        "confidence": ((frames,), np.float64),
        "roi": ((frames, 4), np.float64),
        "timings": ((frames, 4), np.float64),
    }
    for name, (shape, dtype) in expected.items():
        assert f[name].shape == shape, (name, f[name].shape)
        assert f[name].dtype == dtype, (name, f[name].dtype)
    assert f["id"].shape == (frames,) and f["reason"].shape == (frames,)
    assert f["timings"].attrs["columns"] == "roi,reinit,fit,total"
    pose, found = f["pose"][:], f["hand_found"][:]
    has_pose = ~np.isnan(pose).any(axis=1)
    assert (np.isnan(pose).all(axis=1) | has_pose).all()
    assert (found[has_pose] == 1).all()
    lost = int(f["lost"][:].sum())
    if lost_index is not None:
        assert f["lost"][lost_index] == 1 and not has_pose[lost_index]
        reason = f["reason"][lost_index]
        reason = reason.decode() if isinstance(reason, bytes) else reason
        assert reason_part in reason, reason

print(f"track output ok: {frames} frames, {lost} lost")
