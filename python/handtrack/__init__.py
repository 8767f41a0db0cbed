"""handtrack: model-based hand tracking from depth frames (docs/embedding.md).

    import numpy as np, handtrack
    tracker = handtrack.Tracker(hand="adult_medium", camera="kinect_v2")
    result = tracker.track(depth)   # (H, W) float32 metres
    result.joints                   # (21, 3) float64, camera frame, metres
"""
from ._handtrack import (Camera, Error, HandModel, Tracker, TrackResult,
                         data_dir, read_depth, version)

__all__ = ["Camera", "Error", "HandModel", "Tracker", "TrackResult",
           "data_dir", "read_depth", "version"]
__version__ = version()
