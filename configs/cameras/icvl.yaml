format: handtrack.camera
version: 1
name: icvl
description: >-
  ICVL hand posture dataset (Tang et al. 2014), Intel Creative Interactive Gesture Camera (time of flight) at 320 x 240: focal length 241.42, principal point the image centre (docs/datasets.md).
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
