format: handtrack.joint_map
version: 1
dataset: icvl
description: >-
  ICVL's 16 joints (palm; root, mid, tip per digit from the thumb). The palm
  is taken halfway from the wrist to the middle MCP and 'mid' as the PIP (the
  thumb's IP); both are our reading of the dataset, to be corrected by offsets.
# Each joint of the dataset, in its order: the keypoint of ours it is at,
# or a weighted mean of keypoints {keypoint: weight} (weights sum to 1).
# Offsets (metres, hand frame) come from handtrack-bench dataset
# --fit-offsets and are written into a copy of this file.
joints:
  - {name: palm, from: {wrist: 0.5, middle_mcp: 0.5}}
  - {name: thumb_root, from: thumb_mcp}
  - {name: thumb_mid, from: thumb_ip}
  - {name: thumb_tip, from: thumb_tip}
  - {name: index_root, from: index_mcp}
  - {name: index_mid, from: index_pip}
  - {name: index_tip, from: index_tip}
  - {name: middle_root, from: middle_mcp}
  - {name: middle_mid, from: middle_pip}
  - {name: middle_tip, from: middle_tip}
  - {name: ring_root, from: ring_mcp}
  - {name: ring_mid, from: ring_pip}
  - {name: ring_tip, from: ring_tip}
  - {name: little_root, from: little_mcp}
  - {name: little_mid, from: little_pip}
  - {name: little_tip, from: little_tip}
