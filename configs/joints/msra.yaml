format: handtrack.joint_map
version: 1
dataset: msra
description: >-
  MSRA15's 21 joints (wrist; index, middle, ring, little, thumb MCP/PIP/DIP/TIP).
  Its thumb MCP/PIP/DIP/TIP are our thumb CMC/MCP/IP/TIP.
# Each joint of the dataset, in its order: the keypoint of ours it is at,
# or a weighted mean of keypoints {keypoint: weight} (weights sum to 1).
# Offsets (metres, hand frame) come from handtrack-bench dataset
# --fit-offsets and are written into a copy of this file.
joints:
  - {name: wrist, from: wrist}
  - {name: index_mcp, from: index_mcp}
  - {name: index_pip, from: index_pip}
  - {name: index_dip, from: index_dip}
  - {name: index_tip, from: index_tip}
  - {name: middle_mcp, from: middle_mcp}
  - {name: middle_pip, from: middle_pip}
  - {name: middle_dip, from: middle_dip}
  - {name: middle_tip, from: middle_tip}
  - {name: ring_mcp, from: ring_mcp}
  - {name: ring_pip, from: ring_pip}
  - {name: ring_dip, from: ring_dip}
  - {name: ring_tip, from: ring_tip}
  - {name: little_mcp, from: little_mcp}
  - {name: little_pip, from: little_pip}
  - {name: little_dip, from: little_dip}
  - {name: little_tip, from: little_tip}
  - {name: thumb_mcp, from: thumb_cmc}
  - {name: thumb_pip, from: thumb_mcp}
  - {name: thumb_dip, from: thumb_ip}
  - {name: thumb_tip, from: thumb_tip}
