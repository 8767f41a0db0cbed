# The procedural hand mesh: the OpenVDB level set stays private here, so only
# what builds meshes pulls it in (simplification is the hand module's).
handtrack_add_library(NAME mesh
  SOURCES mesh_builder.cc sphere_mesh_hand.cc
  PUBLIC_LIBS handtrack_hand
  PRIVATE_LIBS handtrack_openvdb)
handtrack_add_test(NAME mesh/mesh_builder SOURCES mesh_builder_test.cc LIBS handtrack_mesh)
handtrack_add_test(NAME mesh/sphere_mesh_hand SOURCES sphere_mesh_hand_test.cc LIBS handtrack_mesh)
