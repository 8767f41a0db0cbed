format: handtrack.camera
version: 1
name: fpha_sr300
description: >-
  First-Person Hand Action benchmark (Garcia-Hernando et al. 2018), Intel RealSense SR300 depth at 640 x 480, the depth camera's intrinsics as the dataset publishes them.
width: 640       # pixels
height: 480      # pixels
fx: 475.065948
fy: 475.065857
cx: 315.944855
cy: 245.287079
min_depth: 0.2    # metres
max_depth: 1.5    # metres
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
