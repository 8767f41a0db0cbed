format: handtrack.camera
version: 1
name: kinect_v2
description: >-
  Microsoft Kinect v2 time-of-flight depth camera, the paper's sensor.
  Nominal intrinsics (individual units differ by a few pixels).
width: 512       # pixels
height: 424      # pixels
fx: 365.0        # pixels
fy: 365.0        # pixels
cx: 255.5        # pixels, OpenCV convention (pixel centres at integers)
cy: 211.5        # pixels
min_depth: 0.5   # metres, sensor operating range
max_depth: 4.5   # metres
