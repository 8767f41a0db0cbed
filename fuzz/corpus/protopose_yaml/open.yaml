format: handtrack.protopose
version: 1
name: open
id: 0
description: >-
  Open hand: fingers extended and spread, thumb out to the side.
# Angles in degrees, [mean, jitter]: each sample draws mean +- jitter
# uniformly. Flexion > 0 curls toward the palm; abduction > 0 turns a digit
# toward the little finger. Keys: a joint, "*_suffix" or "prefix_*".
joints:
  "*_mcp": {flexion: [5, 12], abduction: [0, 4], twist: [0, 3]}
  "*_pip": {flexion: [5, 10]}
  "*_dip": {flexion: [5, 10]}
  index_mcp: {flexion: [5, 12], abduction: [-8, 5], twist: [0, 3]}
  ring_mcp: {flexion: [5, 12], abduction: [6, 5], twist: [0, 3]}
  little_mcp: {flexion: [5, 12], abduction: [12, 6], twist: [0, 3]}
  thumb_cmc: {flexion: [0, 10], abduction: [-15, 10], twist: [0, 10]}
  thumb_mcp: {flexion: [5, 10]}
  thumb_ip: {flexion: [5, 10]}
# A digit's curl c ~ U[range] adds c * flexion (per segment) to all three of
# its joints at once.
curl:
  fingers: {range: [0.0, 0.2], flexion: [40, 60, 40]}
