format: handtrack.joint_map
version: 1
dataset: nyu
description: >-
  NYU's 36 points (F1 little .. F4 index, TH thumb; per digit KNU3_A at the
  tip, KNU3_B at the DIP, KNU2_B at the PIP, KNU1_A at the MCP, KNU2_A
  halfway from the DIP to the PIP, KNU1_B a quarter of the way from the MCP
  to the wrist). PALM_1 and PALM_2 are the two sides of the wrist and PALM_3
  the palm's centre, as the published 14-joint evaluations read them;
  PALM_4..6 are not used by those evaluations and are placed on the palm.
  The dataset does not document where its points sit: this is our reading,
  to be corrected by offsets fitted on its training frames
  (docs/datasets.md).
# Each joint of the dataset, in its order: the keypoint of ours it is at,
# or a weighted mean of keypoints {keypoint: weight} (weights sum to 1).
# Offsets (metres, hand frame) come from handtrack-bench dataset
# --fit-offsets and are written into a copy of this file.
joints:
  - {name: F1_KNU3_A, from: little_tip}
  - {name: F1_KNU3_B, from: little_dip}
  - {name: F1_KNU2_A, from: {little_dip: 0.5, little_pip: 0.5}}
  - {name: F1_KNU2_B, from: little_pip}
  - {name: F1_KNU1_A, from: little_mcp}
  - {name: F1_KNU1_B, from: {little_mcp: 0.75, wrist: 0.25}}
  - {name: F2_KNU3_A, from: ring_tip}
  - {name: F2_KNU3_B, from: ring_dip}
  - {name: F2_KNU2_A, from: {ring_dip: 0.5, ring_pip: 0.5}}
  - {name: F2_KNU2_B, from: ring_pip}
  - {name: F2_KNU1_A, from: ring_mcp}
  - {name: F2_KNU1_B, from: {ring_mcp: 0.75, wrist: 0.25}}
  - {name: F3_KNU3_A, from: middle_tip}
  - {name: F3_KNU3_B, from: middle_dip}
  - {name: F3_KNU2_A, from: {middle_dip: 0.5, middle_pip: 0.5}}
  - {name: F3_KNU2_B, from: middle_pip}
  - {name: F3_KNU1_A, from: middle_mcp}
  - {name: F3_KNU1_B, from: {middle_mcp: 0.75, wrist: 0.25}}
  - {name: F4_KNU3_A, from: index_tip}
  - {name: F4_KNU3_B, from: index_dip}
  - {name: F4_KNU2_A, from: {index_dip: 0.5, index_pip: 0.5}}
  - {name: F4_KNU2_B, from: index_pip}
  - {name: F4_KNU1_A, from: index_mcp}
  - {name: F4_KNU1_B, from: {index_mcp: 0.75, wrist: 0.25}}
  - {name: TH_KNU3_A, from: thumb_tip}
  - {name: TH_KNU3_B, from: thumb_ip}
  - {name: TH_KNU2_A, from: {thumb_ip: 0.5, thumb_mcp: 0.5}}
  - {name: TH_KNU2_B, from: thumb_mcp}
  - {name: TH_KNU1_A, from: thumb_cmc}
  - {name: TH_KNU1_B, from: {thumb_cmc: 0.75, wrist: 0.25}}
  - {name: PALM_1, from: {wrist: 1, little_mcp: 0.45, index_mcp: -0.45}}
  - {name: PALM_2, from: {wrist: 1, index_mcp: 0.45, little_mcp: -0.45}}
  - {name: PALM_3, from: {wrist: 0.5, middle_mcp: 0.5}}
  - {name: PALM_4, from: {wrist: 0.5, little_mcp: 0.5}}
  - {name: PALM_5, from: {wrist: 0.5, index_mcp: 0.5}}
  - {name: PALM_6, from: {wrist: 0.75, middle_mcp: 0.25}}
