format: handtrack.camera
version: 1
name: nyu_kinect1
description: >-
  NYU Hand Pose Dataset (Tompson et al. 2014), Kinect v1 (PrimeSense) depth at 640 x 480.
  Intrinsics as the published loaders (e.g. DeepPrior) convert its uvd and xyz
  with (docs/datasets.md).
width: 640       # pixels
height: 480      # pixels
fx: 588.03
fy: 587.07
cx: 320.0
cy: 240.0
min_depth: 0.5    # metres
max_depth: 4.0    # metres
# Noise (docs/sensor_noise.md), used only when rendering with this camera.
noise:
  model: structured_light
  sigma_0: 0.0
  sigma_1: 0.0
  sigma_2: 0.0015          # metres per metre^2
  quantization: 0.001      # metres
  edge_threshold: 0.03     # metres
  flying_pixel_probability: 0.3
  grazing_start_deg: 65
  dropout_probability: 0.005
