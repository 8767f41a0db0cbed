#pragma once

#include <filesystem>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/hand/proto_pose.h"
#include "handtrack/image/sensor_noise.h"

namespace handtrack {

// YAML readers of the project's configuration files. Each file carries
// `format: handtrack.<kind>` and `version: 1`; unknown keys, wrong types and
// out-of-range values are errors naming the file and the field. See
// docs/formats.md.

// configs/cameras/*.yaml (format handtrack.camera).
CameraIntrinsics LoadCamera(const std::filesystem::path& path);
// The camera file's `noise:` section (SensorNoise defaults for fields not
// given; SensorNoise::None() if the file has no section).
SensorNoise LoadSensorNoise(const std::filesystem::path& path);
// The noise a tool's --noise option asks for: "camera" (the camera file's
// model) or "none"; throws on anything else.
SensorNoise ResolveSensorNoise(const std::filesystem::path& camera_file,
                               const std::string& mode);
// A camera by name (configs/cameras/<name>.yaml) or path.
CameraIntrinsics ResolveCamera(const std::string& name_or_path);

// configs/hands/*.yaml (format handtrack.hand_shape); fields not given keep
// DefaultHandShape()'s values.
HandShape LoadHandShape(const std::filesystem::path& path);
// Writes `shape` as a hand-shape YAML that LoadHandShape reads back exactly
// (shortest round-trip decimals), atomically; `description` may be empty.
void SaveHandShape(const HandShape& shape, const std::filesystem::path& path,
                   const std::string& description);

// configs/joint_limits.yaml (format handtrack.joint_limits): per joint
// [min, max] of flexion, abduction, twist (degrees) and scale (ratio). A key
// is a joint name or "*_suffix" (every joint whose name ends so); later keys
// override earlier ones. Joints not named keep JointLimits::Unbounded().
JointLimits LoadJointLimits(const std::filesystem::path& path);
// DataDir()/configs/joint_limits.yaml.
JointLimits DefaultJointLimits();

// A hand model written by ExportGlb (LoadHandMesh) with DefaultJointLimits():
// what every tool that renders or fits the hand loads. A .yaml / .yml path
// is a calibrated hand (format handtrack.calibrated_hand, written by
// handtrack-calibrate; docs/calibration.md): the model is its `mesh`, a
// GLB path relative to the YAML, named after its `name`.
HandModel LoadHandModel(const std::filesystem::path& glb_path);

// protoposes/*.yaml (format handtrack.protopose): mean angles and jitter
// per joint (degrees; keys as for joint limits, plus "prefix_*"), curl
// rules per digit ("fingers" = index to little), and `pinch`.
ProtoPose LoadProtoPose(const std::filesystem::path& path);
// Every protoposes/*.yaml of the data directory, ordered by id; ids must
// be 0..n-1 without gaps or repeats.
std::vector<ProtoPose> LoadProtoPoses(const std::filesystem::path& dir);
std::vector<ProtoPose> DefaultProtoPoses();

// True when a joint name matches a config key: the name itself, "*suffix"
// or "prefix*".
bool JointKeyMatches(const std::string& key, const std::string& joint);

// Rig maps (format handtrack.rig_map): which node of a rigged file is which
// skeleton joint. Every joint of the skeleton must be named.
RigMap LoadRigMap(const std::filesystem::path& path);

}  // namespace handtrack
