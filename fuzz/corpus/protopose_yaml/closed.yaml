format: handtrack.protopose
version: 1
name: closed
id: 2
description: >-
  Closed fist: every finger curled into the palm, thumb across the fingers.
joints:
  "*_mcp": {flexion: [80, 8], abduction: [0, 3]}
  "*_pip": {flexion: [95, 8]}
  "*_dip": {flexion: [55, 10]}
  index_mcp: {flexion: [80, 8], abduction: [3, 3]}
  ring_mcp: {flexion: [80, 8], abduction: [-3, 3]}
  little_mcp: {flexion: [80, 8], abduction: [-7, 3]}
  thumb_cmc: {flexion: [30, 8], abduction: [20, 8], twist: [0, 8]}
  thumb_mcp: {flexion: [40, 10]}
  thumb_ip: {flexion: [35, 12]}
curl:
  fingers: {range: [-0.15, 0.1], flexion: [40, 40, 30]}
