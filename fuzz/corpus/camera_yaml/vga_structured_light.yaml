format: handtrack.camera
version: 1
name: vga_structured_light
description: >-
  A VGA structured-light depth camera (Kinect v1 / PrimeSense class):
  nominal intrinsics.
width: 640       # pixels
height: 480      # pixels
fx: 575.8        # pixels
fy: 575.8        # pixels
cx: 319.5        # pixels, OpenCV convention
cy: 239.5        # pixels
min_depth: 0.5   # metres
max_depth: 4.0   # metres
# Structured-light noise grows with the square of depth (about 1.5 mm at
# 1 m, 2.4 cm at 4 m); edges drop out rather than mix.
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
