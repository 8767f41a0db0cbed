handtrack_add_library(NAME hand
  SOURCES skeleton.cc pose_layout.cc hand_mesh.cc kinematics.cc
          joint_limits.cc hand_shape.cc mesh_io.cc
          proto_pose.cc pose_prior.cc pose_perturbation.cc shape_sampler.cc
          mirror.cc mesh_simplify.cc
  PUBLIC_LIBS handtrack_geometry handtrack_util Eigen3::Eigen
  PRIVATE_LIBS assimp::assimp nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer)
handtrack_add_test(NAME hand/kinematics SOURCES kinematics_test.cc LIBS handtrack_hand)
# These two build hands with the procedural mesher.
handtrack_add_test(NAME hand/mesh_io SOURCES mesh_io_test.cc LIBS handtrack_hand handtrack_mesh)
handtrack_add_test(NAME hand/shipped_models SOURCES shipped_models_test.cc LIBS handtrack_hand handtrack_mesh)
handtrack_add_test(NAME hand/proto_pose SOURCES proto_pose_test.cc LIBS handtrack_hand)
handtrack_add_test(NAME hand/shape_sampler SOURCES shape_sampler_test.cc LIBS handtrack_hand)
handtrack_add_test(NAME hand/mirror SOURCES mirror_test.cc LIBS handtrack_hand handtrack_io)
handtrack_add_test(NAME hand/mesh_simplify SOURCES mesh_simplify_test.cc LIBS handtrack_hand)
