#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/output.h"

namespace handtrack {

// Pose files (JSON, format "handtrack.pose", version 1):
//   {"format": "handtrack.pose", "version": 1,
//    "angles": "radians" | "degrees",      (joint angles; default radians)
//    "poses": [ {"translation_z": 0.5, "index_pip_flexion": 1.2, ...}, ...]}
// Each pose names parameters of PoseLayout::Hand(); unnamed ones keep the
// rest pose. A pose may instead be {"theta": [all parameters in order]}. A
// single pose may be given at top level as "pose" instead of "poses".
// The rotation quaternion is normalized on reading.
std::vector<Eigen::VectorXd> LoadPoses(const std::filesystem::path& path);

// Writes poses with every parameter named (radians).
void WritePoses(const std::filesystem::path& path,
                const std::vector<Eigen::VectorXd>& poses);

// Writes a pose file one pose at a time (memory does not grow with the
// count): through an OutputFile, so `path` appears only after Close().
class PoseFileWriter {
 public:
  explicit PoseFileWriter(const std::filesystem::path& path);
  ~PoseFileWriter();
  void Add(const Eigen::VectorXd& theta);
  void Close();
  long count() const { return count_; }

 private:
  std::unique_ptr<OutputFile> output_;
  std::ofstream out_;
  long count_ = 0;
};

}  // namespace handtrack
