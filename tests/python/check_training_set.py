"""Reads a handtrack training set with h5py and checks its documented schema
(docs/formats.md). Usage: check_training_set.py FILE COUNT ROI_SIZE"""
import sys

import h5py
import numpy as np

path, count, size = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
f = h5py.File(path, "r")
attrs = f.attrs
assert attrs["format"] == "handtrack.training_set", attrs["format"]
assert int(attrs["version"]) == 1
assert int(attrs["count"]) == count and int(attrs["roi_size"]) == size
pose_names = attrs["pose_names"].split(",")
assert len(pose_names) == 74 and pose_names[3] == "translation_x", pose_names[:4]
expected = {
    "depth": ((count, size, size), np.float32),
    "labels": ((count, size, size), np.uint8),
    "box": ((count, 4), np.float64),
    "pose": ((count, 74), np.float64),
    "joints": ((count, 21, 3), np.float32),
    "rotation_bin": ((count,), np.int32),
    "proto_pose": ((count,), np.int32),
    "rotation_bins": ((128, 4), np.float64),
}
for name, (shape, dtype) in expected.items():
    assert f[name].shape == shape, (name, f[name].shape)
    assert f[name].dtype == dtype, (name, f[name].dtype)
bins = f["rotation_bins"][:]
assert np.allclose(np.linalg.norm(bins, axis=1), 1.0)
q = f["pose"][:, 6:10]
nearest = np.argmax(np.abs(q @ bins.T), axis=1)
assert (nearest == f["rotation_bin"][:]).all()
assert (f["labels"][:] < 18).all() and (f["labels"][:] >= 2).any()
depth = f["depth"][:]
zbg = float(attrs["background_depth"])
assert ((depth > 0) & ((depth < float(attrs["camera_max_depth"]) + 1e-3) | (depth == zbg))).all()
print("%s: schema ok (%d samples of %dx%d)" % (path, count, size, size))
