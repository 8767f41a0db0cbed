format: handtrack.camera
version: 1
name: msra
description: >-
  MSRA15 hand gesture dataset (Sun et al. 2015), the same Creative camera as ICVL at 320 x 240; intrinsics from the dataset's readme: principal point (160, 120), focal length 241.42.
width: 320       # pixels
height: 240      # pixels
fx: 241.42
fy: 241.42
cx: 160.0
cy: 120.0
min_depth: 0.15    # metres
max_depth: 1.0    # metres
# Noise (docs/sensor_noise.md), used only when rendering with this camera.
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
