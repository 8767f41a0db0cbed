# A rig map whose node names do not exist in handtrack's own meshes
# (names in the style of a Mixamo rig): importing must fail clearly.
format: handtrack.rig_map
version: 1
unit_scale: 0.01
joint_frames: positions
joints:
  forearm: mixamorig:Forearm
  wrist: mixamorig:Wrist
  thumb_cmc: mixamorig:ThumbCmc
  thumb_mcp: mixamorig:ThumbMcp
  thumb_ip: mixamorig:ThumbIp
  thumb_tip: mixamorig:ThumbTip
  index_mcp: mixamorig:IndexMcp
  index_pip: mixamorig:IndexPip
  index_dip: mixamorig:IndexDip
  index_tip: mixamorig:IndexTip
  middle_mcp: mixamorig:MiddleMcp
  middle_pip: mixamorig:MiddlePip
  middle_dip: mixamorig:MiddleDip
  middle_tip: mixamorig:MiddleTip
  ring_mcp: mixamorig:RingMcp
  ring_pip: mixamorig:RingPip
  ring_dip: mixamorig:RingDip
  ring_tip: mixamorig:RingTip
  little_mcp: mixamorig:LittleMcp
  little_pip: mixamorig:LittlePip
  little_dip: mixamorig:LittleDip
  little_tip: mixamorig:LittleTip
