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
# Time-of-flight noise (docs/sensor_noise.md): about 1.5 mm at 0.5 m and
# 5 mm at 2 m, mm quantization, mixed ("flying") pixels at depth edges,
# dropouts at grazing angles and a few random invalid pixels.
noise:
  model: time_of_flight
  sigma_0: 0.0005          # metres
  sigma_1: 0.0022          # metres per metre of depth
  sigma_2: 0.0             # metres per metre^2
  quantization: 0.001      # metres
  edge_threshold: 0.03     # metres
  flying_pixel_probability: 0.5
  grazing_start_deg: 70
  dropout_probability: 0.002
