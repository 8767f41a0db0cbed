format: handtrack.protopose
version: 1
name: pinching
id: 5
description: >-
  Pinching: thumb tip on the index tip; the other fingers anywhere from
  extended (an "OK" sign) to curled.
joints:
  index_mcp: {flexion: [40, 10], abduction: [0, 4]}
  index_pip: {flexion: [45, 10]}
  index_dip: {flexion: [25, 10]}
  # Start of the thumb's contact solve; the jitter is applied after it.
  thumb_cmc: {flexion: [20, 3], abduction: [10, 3], twist: [0, 5]}
  thumb_mcp: {flexion: [20, 3]}
  thumb_ip: {flexion: [20, 3]}
curl:
  middle: {range: [0.0, 1.0], flexion: [80, 95, 55]}
  ring: {range: [0.0, 1.0], flexion: [80, 95, 55]}
  little: {range: [0.0, 1.0], flexion: [80, 95, 55]}
# Solve the thumb so its tip meets the index tip.
pinch: true
