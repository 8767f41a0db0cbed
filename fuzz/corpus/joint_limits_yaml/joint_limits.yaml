format: handtrack.joint_limits
version: 1
description: >-
  Anatomical ranges per articulated joint. Angles in degrees about the joint's
  local axes (flexion: +x curls toward the palm; abduction: +z turns the digit
  toward the little finger; twist: about the bone). Scale is the joint's
  relative scale. Keys are joint names or "*_suffix"; later keys override.
joints:
  "*_cmc": {scale: [0.85, 1.15], flexion: [-20, 50], abduction: [-40, 40], twist: [-30, 30]}
  "*_mcp": {scale: [0.85, 1.15], flexion: [-25, 90], abduction: [-20, 20], twist: [-8, 8]}
  "*_pip": {scale: [0.85, 1.15], flexion: [-5, 110], abduction: [-3, 3], twist: [-3, 3]}
  "*_dip": {scale: [0.85, 1.15], flexion: [-10, 90], abduction: [-3, 3], twist: [-3, 3]}
  thumb_mcp: {scale: [0.85, 1.15], flexion: [-10, 70], abduction: [-12, 12], twist: [-10, 10]}
  thumb_ip: {scale: [0.85, 1.15], flexion: [-15, 90], abduction: [-3, 3], twist: [-3, 3]}
  wrist: {scale: [0.85, 1.15], flexion: [-70, 80], abduction: [-30, 20], twist: [-10, 10]}
