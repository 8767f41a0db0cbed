format: handtrack.protopose
version: 1
name: half_open
id: 4
description: >-
  Half open: every digit partly curled, as when reaching for a ball.
joints:
  "*_mcp": {flexion: [35, 12], abduction: [0, 5], twist: [0, 3]}
  "*_pip": {flexion: [45, 12]}
  "*_dip": {flexion: [30, 12]}
  thumb_cmc: {flexion: [15, 10], abduction: [0, 12], twist: [0, 8]}
  thumb_mcp: {flexion: [20, 10]}
  thumb_ip: {flexion: [20, 12]}
curl:
  fingers: {range: [-0.3, 0.3], flexion: [40, 50, 40]}
  thumb: {range: [-0.3, 0.3], flexion: [20, 25, 25]}
