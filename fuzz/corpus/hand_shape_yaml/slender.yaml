# Procedural hand shape. Lengths in metres (multiplied by scale); model frame:
# origin at the wrist centre, +y toward the middle finger, +z out of the palm,
# +x toward the thumb (right hand). See docs/hand_model.md.
format: handtrack.hand_shape
version: 1
description: 'Slender right hand: long thin fingers, narrow palm and forearm.'
name: slender
scale: 1.0
palm: {thickness_wrist: 0.026, thickness_knuckles: 0.021, wrist_width: 0.054}
forearm: {length: 0.22, width_wrist: 0.052, thickness_wrist: 0.036, width_far: 0.066, thickness_far: 0.052}
blend: {palm: 0.01, digit: 0.006, forearm: 0.015}
digits:
  thumb:
    base: [0.02, 0.02, 0.006]
    rest_rotation_deg: [10.0, -45.0, -50.0]
    lengths: [0.045, 0.032, 0.026]
    radii: [0.01063, 0.0085, 0.00782, 0.00646]
  index:
    base: [0.031, 0.09, 0.0]
    rest_rotation_deg: [0.0, -5.0, 0.0]
    lengths: [0.0475, 0.0281, 0.0238]
    radii: [0.00765, 0.00697, 0.0062, 0.00544]
  middle:
    base: [0.01, 0.095, 0.0]
    rest_rotation_deg: [0.0, 0.0, 0.0]
    lengths: [0.0518, 0.0324, 0.0248]
    radii: [0.0079, 0.00723, 0.00646, 0.00561]
  ring:
    base: [-0.011, 0.09, 0.0]
    rest_rotation_deg: [0.0, 5.0, 0.0]
    lengths: [0.0486, 0.0302, 0.0248]
    radii: [0.00748, 0.0068, 0.00604, 0.00527]
  little:
    base: [-0.031, 0.08, 0.0]
    rest_rotation_deg: [0.0, 11.0, 0.0]
    lengths: [0.0378, 0.0227, 0.0216]
    radii: [0.00663, 0.00595, 0.00535, 0.00476]
