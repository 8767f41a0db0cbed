#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"

namespace handtrack {

// The public depth datasets' layouts as they are distributed, and ours
// (docs/datasets.md). Every reader returns depth in metres (invalid pixels
// = z_bg) and joints in metres in the camera frame of our convention
// (x right, y down, z forward), in the dataset's own joint order; every
// writer takes the same and stores them the way the dataset does.
//   handtrack  a sequence folder: depth/NNNNNN.png (16-bit mm) and
//              ground_truth.jsonl ({"frame", "joints"} per line); also
//              reads a SYNTHETIC folder (frames/).
//   nyu        depth_K_NNNNNNN.png (RGB PNG: depth mm = G << 8 | B) and
//              joint_data.mat (joint_xyz [kinects, N, 36, 3], mm, y up;
//              joint_uvd; joint_names).
//   icvl       labels.txt (a path and 16 joints x (u, v, d mm) per line)
//              with the 16-bit PNGs under Depth/.
//   msra       NNNNNN_depth.bin (6 uint32: width height left top right
//              bottom, then the box's float mm, rows first) and joint.txt
//              (the frame count, then 21 x (x, y, z) mm per line, y up,
//              z negative).
//   hands2017  images/image_DNNNNNNNN.png (16-bit mm) and
//              Training_Annotation.txt (a name and 21 x (x, y, z) mm).
//   fpha       depth/depth_NNNN.png (16-bit mm) and skeleton.txt (the
//              frame index and 21 x (x, y, z) mm per line).
enum class DatasetLayout { kHandtrack, kNyu, kIcvl, kMsra, kHands2017, kFpha };

// "handtrack", "nyu", "icvl", "msra", "hands2017", "fpha".
const std::vector<std::string>& DatasetLayoutNames();
// Throws naming the known layouts on an unknown name.
DatasetLayout ParseDatasetLayout(const std::string& name);
std::string DatasetLayoutName(DatasetLayout layout);
// The layout's camera in configs/cameras/ (nyu_kinect1, icvl, msra,
// hands2017_sr300, fpha_sr300); "" for ours, whose camera is the set's.
std::string DatasetCameraName(DatasetLayout layout);
// The layout's joints in its own order: 36 for NYU, 16 for ICVL, 21
// otherwise (ours: KeypointJoints()' names).
const std::vector<std::string>& DatasetJointNames(DatasetLayout layout);

// The camera of a set in a layout: `flag` (a name or YAML path) when given,
// else the layout's camera; for ours the camera of the benchmark manifest
// of <input> (SYNTHETIC) or <input>/../.. (FINGERPAINT, foreign), else
// kinect_v2.
CameraIntrinsics DatasetInputCamera(DatasetLayout layout,
                                    const std::filesystem::path& input,
                                    const std::string& flag);

struct DatasetReadOptions {
  // The annotation file ("" = the layout's own name inside the input:
  // joint_data.mat, labels.txt, joint.txt, Training_Annotation.txt,
  // skeleton.txt, ground_truth.jsonl). Without one the frames are read
  // without joints, except for ICVL whose frame list is its label file.
  std::filesystem::path annotations;
  int nyu_kinect = 1;  // NYU: which of the three Kinects, 1..3
  float z_bg = 10.0f;  // invalid pixels become this depth (metres)
};

// The frames (and joints) of one sequence folder in a layout. Every error
// names the file (and line or frame) and the problem.
class DatasetReader {
 public:
  // Lists the frames and reads the annotations; throws when the input or
  // annotations are missing or malformed, or when an annotation does not
  // match the frames (count, joint count, sizes in the header).
  static DatasetReader Open(DatasetLayout layout,
                            const std::filesystem::path& input,
                            const CameraIntrinsics& camera,
                            const DatasetReadOptions& options = {});
  DatasetReader(DatasetReader&&) noexcept;
  DatasetReader& operator=(DatasetReader&&) noexcept;
  ~DatasetReader();

  DatasetLayout layout() const;
  long size() const;
  // Frame i's id: its file stem.
  std::string Name(long i) const;
  const std::filesystem::path& FramePath(long i) const;
  // Frame i in metres; throws naming the file when it cannot be read or is
  // not camera-sized. Non-finite, zero and negative depths are invalid.
  DepthImage Read(long i) const;
  bool has_joints() const;
  // Frame i's joints (3 x DatasetJointNames(layout).size()), camera frame,
  // metres; throws when the set has no joints.
  const Eigen::Matrix3Xd& Joints(long i) const;
  // The annotation file read ("" when none).
  const std::filesystem::path& annotations() const;
  // Ours only: the joint convention the set's joints follow ("handtrack",
  // or the layout whose joints a conversion kept).
  const std::string& convention() const;

  struct Impl;  // the implementation's

 private:
  explicit DatasetReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Writes frames and joints into `dir` (typically an OutputDirectory's
// temporary) in a layout; Close() writes the annotations. Every write is
// checked. Depth is stored in whole millimetres (MSRA: as floats).
class DatasetWriter {
 public:
  // `convention` (ours only): the joint convention the joints follow.
  DatasetWriter(DatasetLayout layout, const std::filesystem::path& dir,
                const CameraIntrinsics& camera, float z_bg,
                const std::string& convention = "handtrack");
  DatasetWriter(DatasetWriter&&) noexcept;
  ~DatasetWriter();
  // `joints`: 3 x DatasetJointNames(layout).size() (ours: any count with a
  // convention other than "handtrack"), camera frame, metres; empty for no
  // joints (then no frame may have joints; ICVL and MSRA need them).
  void Add(const DepthImage& depth, const Eigen::Matrix3Xd& joints);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace handtrack
