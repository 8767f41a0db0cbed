#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "handtrack/hand/hand_model.h"

namespace handtrack {

// Names which bone / node of a rigged file is which skeleton joint, and how
// to turn the file's rig into a Skeleton.
struct RigMap {
  // Skeleton joint name (HandJointDefs()) -> node name in the file. Every
  // joint must be mapped, each to a different node.
  std::map<std::string, std::string> joint_to_node;
  // File units to metres (e.g. 0.01 for a file in centimetres).
  double unit_scale = 1.0;
  // How the joint frames' axes are obtained:
  // "file": each joint frame is the rotation of its node's bind (rest)
  //   frame in the file (exact for files written by ExportGlb);
  // "positions": frames are rebuilt from the joint positions alone, for
  //   foreign rigs whose bone axes follow other conventions (see
  //   ImportRiggedMesh). Requires a RIGHT hand.
  std::string joint_frames = "positions";
  // "positions" only: roll of the thumb's joint frames about the thumb bone
  // (right-handed about the bone's distal direction), degrees, from the palm
  // x axis made orthogonal to the bone. The default is the roll of the
  // procedural thumb (DefaultHandShape() at the time of writing, rest
  // rotation 10, -45, -50 deg): a relaxed right thumb, whose nail faces
  // roughly a right angle away from the fingernails. Measure it for rigs
  // whose thumb differs much.
  double thumb_roll_deg = -58.0;

  // Empty when valid, otherwise the first problem (naming the field).
  std::string Validate() const;
};

// Every joint maps to the node of the same name, joint_frames = "file",
// unit_scale = 1: the rig map of files written by ExportGlb.
RigMap IdentityRigMap();

// Writes `model` as glTF 2.0 binary through assimp's "glb2" exporter, via a
// temporary file renamed into place (WriteFileAtomically). The file holds:
// - a root node named model.name (the model's name; it must be non-empty
//   and differ from every joint name and from "hand_mesh");
// - one node per joint, named after the joint, nested following the
//   skeleton's parents, whose transforms are the rest frames relative to the
//   parent (rest frames are rigid);
// - a node "hand_mesh" (identity transform, child of the root) with one
//   skinned mesh: float positions, normals, JOINTS_0 / float WEIGHTS_0 with
//   the inverse bind matrices joint_from_model_rest, and the vertex part
//   labels as integer-valued floats in TEXCOORD_0.u. Its material is named
//   "handtrack_hand_v1", which marks the file format and version and tells
//   ImportRiggedMesh that TEXCOORD_0.u holds labels.
// Triangle labels are not stored: import recomputes them with
// HandMesh::ComputeTriangleLabels(), so this throws unless the model's
// triangle labels follow that rule (BuildHandModel's do). Joint limits are
// not stored either. Throws naming `path` on invalid models or write errors.
void ExportGlb(const HandModel& model, const std::filesystem::path& path);

// Reads any assimp-readable rigged file (glTF / GLB, FBX, Collada, ...) as a
// HandModel whose rest pose is the file's bind pose, in metres (file units
// times rig.unit_scale) in the frame of the file's scene root.
//
// - All triangle meshes of the scene are merged, their vertices moved into
//   the root frame by their node's global transform. A mesh without bones
//   is attached rigidly (weight 1) to the nearest mapped ancestor of its
//   node. Files other than .glb / .gltf get assimp's JoinIdenticalVertices
//   (their readers split every face corner into its own vertex).
// - Weighted file bones map to joints through `rig`; a bone whose node is
//   not mapped folds its weights into its nearest mapped ancestor node (an
//   error naming the bone if there is none). The skeleton's hierarchy is
//   always HandJointDefs()' (files may list joints as flat siblings).
// - Joint positions: a weighted joint's is its bind pose (mesh node's global
//   transform times the inverse of the bone's offset matrix). Joints whose
//   nodes carry no weights (assimp drops such bones, e.g. fingertips) are
//   placed by their aiNode transform relative to the nearest ancestor that
//   has a bind pose, or by their global node transform if none has.
// - Joint frames, rig.joint_frames == "file": the nearest rotation to the
//   file's frame (throws on mirrored frames). "positions" (right hand only):
//   wrist y toward the middle MCP, z = the palmar normal of the wrist, index
//   MCP and little MCP, made orthogonal to y, x = y x z (toward the thumb);
//   finger joints y toward the child joint, x = the wrist's x made
//   orthogonal to y, z = x x y; thumb joints likewise with x then rolled
//   about y by rig.thumb_roll_deg; tips copy their parent's frame; the
//   forearm takes the wrist's axes at its own position.
// - Skin: influences summed per joint, the largest kMaxInfluences kept
//   (ties to the lower joint index) and renormalized. Throws if a vertex's
//   raw weights do not sum to 1 within 1e-3 (assimp 5.2 reads weights stored
//   as normalized integers as zeros).
// - Part labels: read from files written by ExportGlb; otherwise each
//   vertex takes its dominant joint's JointDef::part_label (for joints
//   without one, e.g. tips, the nearest ancestor's). Triangle labels follow
//   HandMesh::ComputeTriangleLabels().
// - Name: the root node's name for our own files, else the file's stem.
// - Limits: JointLimits::Unbounded() (load limits from the config).
// Throws handtrack::Error naming the path on: an invalid rig map, a missing
// or unreadable file (with assimp's error), a rig map naming a node absent
// from the file (naming the joint and node), unmappable bones, bad weights,
// degenerate joint positions, or a model failing HandModel::Validate.
HandModel ImportRiggedMesh(const std::filesystem::path& path,
                           const RigMap& rig);

// Loads a model written by ExportGlb: ImportRiggedMesh(path,
// IdentityRigMap()), with unbounded joint limits. Tools that fit poses load
// through io/config_io.h's LoadHandModel, which adds the default limits.
HandModel LoadHandMesh(const std::filesystem::path& glb_path);

}  // namespace handtrack
