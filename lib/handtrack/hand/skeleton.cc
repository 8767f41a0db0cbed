#include "handtrack/hand/skeleton.h"

#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

std::vector<JointDef> MakeJointDefs() {
  std::vector<JointDef> joints;
  joints.push_back({"forearm", -1, false, -1, -1, kLabelForearm});
  joints.push_back({"wrist", 0, true, -1, -1, kLabelPalm});
  const char* thumb[] = {"cmc", "mcp", "ip", "tip"};
  const char* finger[] = {"mcp", "pip", "dip", "tip"};
  const auto& digits = DigitNames();
  for (int d = 0; d < static_cast<int>(digits.size()); ++d) {
    int parent = 1;
    for (int s = 0; s < 4; ++s) {
      JointDef j;
      j.name = digits[d] + "_" + (d == 0 ? thumb[s] : finger[s]);
      j.parent = parent;
      j.articulated = s < 3;
      j.digit = d;
      j.segment = s;
      j.part_label = s < 3 ? kLabelFirstDigitSegment + 3 * d + s : 0;
      parent = static_cast<int>(joints.size());
      joints.push_back(j);
    }
  }
  return joints;
}

}  // namespace

const std::vector<std::string>& DigitNames() {
  static const std::vector<std::string> names = {"thumb", "index", "middle",
                                                 "ring", "little"};
  return names;
}

const std::vector<JointDef>& HandJointDefs() {
  static const std::vector<JointDef> defs = MakeJointDefs();
  return defs;
}

int NumPartLabels() {
  return kLabelFirstDigitSegment + 3 * static_cast<int>(DigitNames().size());
}

std::string PartLabelName(int label) {
  if (label == kLabelBackground) return "background";
  if (label == kLabelForearm) return "forearm";
  if (label == kLabelPalm) return "palm";
  HT_CHECK(label >= kLabelFirstDigitSegment && label < NumPartLabels(),
           "part label out of range: ", label);
  const int k = label - kLabelFirstDigitSegment;
  return DigitNames()[k / 3] + "_" + std::to_string(k % 3);
}

int FindJoint(const std::string& name) {
  const auto& defs = HandJointDefs();
  for (size_t j = 0; j < defs.size(); ++j) {
    if (defs[j].name == name) return static_cast<int>(j);
  }
  HT_THROW("unknown hand joint '", name, "'");
}

int AnchorJoint() {
  static const int anchor = FindJoint("wrist");
  return anchor;
}

const std::vector<int>& KeypointJoints() {
  static const std::vector<int> keypoints = [] {
    std::vector<int> k = {AnchorJoint()};
    const auto& defs = HandJointDefs();
    for (size_t j = 0; j < defs.size(); ++j) {
      if (defs[j].digit >= 0) k.push_back(static_cast<int>(j));
    }
    return k;
  }();
  return keypoints;
}

void Skeleton::Validate() const {
  HT_CHECK(model_from_joint_rest.size() == joints.size(), "skeleton has ",
           joints.size(), " joints but ", model_from_joint_rest.size(),
           " rest frames");
  for (int j = 0; j < NumJoints(); ++j) {
    HT_CHECK(joints[j].parent < j, "joint ", joints[j].name,
             ": parent must come before the joint");
    const Eigen::Matrix3d r = model_from_joint_rest[j].linear();
    HT_CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                 r.determinant() > 0,
             "joint ", joints[j].name, ": rest frame is not a rotation");
  }
}

}  // namespace handtrack
