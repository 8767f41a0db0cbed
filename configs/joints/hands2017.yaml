format: handtrack.joint_map
version: 1
dataset: hands2017
description: >-
  HANDS 2017 / BigHand2.2M's 21 joints in BigHand2.2M's order (wrist, the five MCPs, then
  PIP/DIP/TIP per digit from the thumb). Its thumb MCP/PIP/DIP/TIP are our
  thumb CMC/MCP/IP/TIP.
# Each joint of the dataset, in its order: the keypoint of ours it is at,
# or a weighted mean of keypoints {keypoint: weight} (weights sum to 1).
# Offsets (metres, hand frame) come from handtrack-bench dataset
# --fit-offsets and are written into a copy of this file.
joints:
  - {name: Wrist, from: wrist}
  - {name: TMCP, from: thumb_cmc}
  - {name: IMCP, from: index_mcp}
  - {name: MMCP, from: middle_mcp}
  - {name: RMCP, from: ring_mcp}
  - {name: PMCP, from: little_mcp}
  - {name: TPIP, from: thumb_mcp}
  - {name: TDIP, from: thumb_ip}
  - {name: TTIP, from: thumb_tip}
  - {name: IPIP, from: index_pip}
  - {name: IDIP, from: index_dip}
  - {name: ITIP, from: index_tip}
  - {name: MPIP, from: middle_pip}
  - {name: MDIP, from: middle_dip}
  - {name: MTIP, from: middle_tip}
  - {name: RPIP, from: ring_pip}
  - {name: RDIP, from: ring_dip}
  - {name: RTIP, from: ring_tip}
  - {name: PPIP, from: little_pip}
  - {name: PDIP, from: little_dip}
  - {name: PTIP, from: little_tip}
