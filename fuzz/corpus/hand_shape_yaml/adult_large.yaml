# Procedural hand shape. Lengths in metres (multiplied by scale); model frame:
# origin at the wrist centre, +y toward the middle finger, +z out of the palm,
# +x toward the thumb (right hand). See docs/hand_model.md.
format: handtrack.hand_shape
version: 1
description: 'Adult large right hand: 10% larger than adult_medium, thicker palm and forearm.'
name: adult_large
scale: 1.1
palm: {thickness_wrist: 0.032, thickness_knuckles: 0.024, wrist_width: 0.06}
forearm: {length: 0.22, width_wrist: 0.058, thickness_wrist: 0.04, width_far: 0.082, thickness_far: 0.066}
blend: {palm: 0.01, digit: 0.006, forearm: 0.015}
digits:
  thumb:
    base: [0.02, 0.02, 0.006]
    rest_rotation_deg: [10.0, -45.0, -50.0]
    lengths: [0.045, 0.032, 0.026]
    radii: [0.0125, 0.01, 0.0092, 0.0076]
  index:
    base: [0.031, 0.09, 0.0]
    rest_rotation_deg: [0.0, -5.0, 0.0]
    lengths: [0.044, 0.026, 0.022]
    radii: [0.009, 0.0082, 0.0073, 0.0064]
  middle:
    base: [0.01, 0.095, 0.0]
    rest_rotation_deg: [0.0, 0.0, 0.0]
    lengths: [0.048, 0.03, 0.023]
    radii: [0.0093, 0.0085, 0.0076, 0.0066]
  ring:
    base: [-0.011, 0.09, 0.0]
    rest_rotation_deg: [0.0, 5.0, 0.0]
    lengths: [0.045, 0.028, 0.023]
    radii: [0.0088, 0.008, 0.0071, 0.0062]
  little:
    base: [-0.031, 0.08, 0.0]
    rest_rotation_deg: [0.0, 11.0, 0.0]
    lengths: [0.035, 0.021, 0.02]
    radii: [0.0078, 0.007, 0.0063, 0.0056]
