format: handtrack.protopose
version: 1
name: flat
id: 1
description: >-
  Flat hand: fingers straight and together, thumb alongside the index.
joints:
  "*_mcp": {flexion: [0, 6], abduction: [0, 2]}
  "*_pip": {flexion: [2, 5]}
  "*_dip": {flexion: [2, 5]}
  # Close the rest-pose splay (index -5, ring +5, little +11 degrees).
  index_mcp: {flexion: [0, 6], abduction: [4, 2]}
  ring_mcp: {flexion: [0, 6], abduction: [-4, 2]}
  little_mcp: {flexion: [0, 6], abduction: [-9, 2]}
  thumb_cmc: {flexion: [0, 6], abduction: [15, 5], twist: [0, 5]}
  thumb_mcp: {flexion: [5, 6]}
  thumb_ip: {flexion: [0, 6]}
