format: handtrack.protopose
version: 1
name: pointing
id: 3
description: >-
  Pointing: index extended, the other fingers curled, thumb over the middle
  finger.
joints:
  "*_mcp": {flexion: [80, 8], abduction: [0, 3]}
  "*_pip": {flexion: [95, 8]}
  "*_dip": {flexion: [55, 10]}
  ring_mcp: {flexion: [80, 8], abduction: [-3, 3]}
  little_mcp: {flexion: [80, 8], abduction: [-7, 3]}
  index_mcp: {flexion: [5, 12], abduction: [0, 5], twist: [0, 3]}
  index_pip: {flexion: [5, 10]}
  index_dip: {flexion: [5, 10]}
  thumb_cmc: {flexion: [30, 8], abduction: [15, 8], twist: [0, 8]}
  thumb_mcp: {flexion: [35, 10]}
  thumb_ip: {flexion: [30, 12]}
curl:
  index: {range: [0.0, 0.25], flexion: [40, 50, 30]}
