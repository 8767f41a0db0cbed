#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace handtrack {

// How a dataset's joints follow from our 21 keypoints (configs/joints/*.yaml,
// format handtrack.joint_map; docs/datasets.md): each dataset joint is a
// weighted mean of keypoints plus an optional offset in the hand frame
// (HandFrame), the offsets being what handtrack-bench dataset
// --fit-offsets estimates on annotated training frames.
struct JointMapEntry {
  std::string name;                                  // the dataset's joint
  std::vector<std::pair<int, double>> from;          // keypoint index, weight
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // metres, hand frame
};

struct JointMap {
  std::string dataset;  // a DatasetLayoutNames() entry
  std::string description;
  std::vector<JointMapEntry> joints;  // DatasetJointNames(dataset) order
  bool has_offsets = false;           // some offset is not zero

  // The dataset's joints (3 x joints.size()) of 21 keypoints (3 x 21,
  // KeypointJoints() order, any frame), with or without the offsets.
  Eigen::Matrix3Xd Apply(const Eigen::Matrix3Xd& keypoints,
                         bool with_offsets = true) const;
};

// The hand frame of 21 keypoints, as a rotation whose columns are its axes:
// y from the wrist to the middle MCP, x along the little-to-index MCP
// direction made orthogonal to y, z = x cross y. A rotation only: offsets
// are added to the mapped point. x points toward the thumb for a right
// hand and away from it for a left one, so offsets fitted on one side's
// hands do not carry over to the other's.
Eigen::Matrix3d HandFrame(const Eigen::Matrix3Xd& keypoints);

// Reads a joint map; throws naming the file and field on unknown keypoints,
// weights that do not sum to 1, or a joint list other than the dataset's.
JointMap LoadJointMap(const std::filesystem::path& path);
// A name in configs/joints/ or a YAML path.
JointMap ResolveJointMap(const std::string& name_or_path);
// Writes `map` (with its offsets) as a YAML LoadJointMap reads back,
// atomically.
void SaveJointMap(const JointMap& map, const std::filesystem::path& path);

// Sets each joint's offset to the mean, over the frames, of
// HandFrame(estimate)^T (truth - Apply(estimate, false)): the fixed
// displacement between where our keypoints put a dataset joint and where
// the dataset annotates it. `estimates` holds 21 keypoints per frame,
// `truths` the dataset's joints; frames with an empty estimate, and frames
// whose mean joint error before offsets exceeds `max_mean_error` (metres:
// tracking failures, not the conventions' difference), are skipped.
// Returns the number of frames used (offsets unchanged when none).
long FitJointOffsets(
    const std::vector<Eigen::Matrix3Xd>& estimates,
    const std::vector<Eigen::Matrix3Xd>& truths, JointMap* map,
    double max_mean_error = std::numeric_limits<double>::infinity());

// Converts joints from one dataset convention to another (names as
// DatasetLayoutNames(), with the shipped maps): equal joint lists are
// copied; ours go through the target's map; a convention whose map holds
// each of our 21 keypoints as one of its joints (MSRA, HANDS2017, FPHA) is
// first turned back into ours. The constructor throws when neither holds
// (ICVL's or NYU's joints into another dataset's).
class JointConversion {
 public:
  JointConversion(const std::string& from, const std::string& to);
  Eigen::Matrix3Xd operator()(const Eigen::Matrix3Xd& joints) const;

 private:
  std::vector<int> to_ours_;  // ours[k] = joints[to_ours_[k]]; empty: none
  bool copy_ = false;
  JointMap map_;  // ours -> to
};

}  // namespace handtrack
