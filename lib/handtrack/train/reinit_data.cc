#include "handtrack/train/reinit_data.h"

#include <algorithm>
#include <cmath>

#include "handtrack/dataset/training_set.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/util/error.h"

namespace handtrack {

void ReinitData::Add(const TrainingSetInfo& info, const RotationBins& bin_set,
                     const TrainingSample& s) {
  const int size = info.roi_size;
  HT_CHECK(s.roi_depth.width() == size && s.roi_depth.height() == size,
           "reinitializer data: RoI is not ", size, "x", size);
  rois.push_back(s.roi_depth);
  cameras.push_back(info.camera.Crop(s.box, size, size));
  const Eigen::Quaterniond q = PoseLayout::Rotation(s.theta).normalized();
  camera_rotations.push_back(q);
  const Eigen::Quaterniond r =
      (FrameRotation(frame, cameras.back()).conjugate() * q).normalized();
  rotations.push_back(r);
  bins.push_back(frame == RotationFrame::kCamera ? s.rotation_bin
                                                 : bin_set.Nearest(r));
  wrists.push_back(PoseLayout::Translation(s.theta));
  proto_poses.push_back(s.proto_pose);
  z_bg = info.background_depth;
}

std::vector<float> ReinitData::Focals() const {
  std::vector<float> focal(size());
  for (long i = 0; i < size(); ++i) focal[i] = float(cameras[i].fx);
  return focal;
}

ReinitData ReinitData::Read(const std::filesystem::path& path,
                            RotationFrame frame, long first, long count,
                            const ProgressFn& progress) {
  TrainingSetReader reader(path);
  const TrainingSetInfo& info = reader.info();
  if (count < 0) count = info.count - first;
  HT_CHECK(first >= 0 && count >= 0 && first + count <= info.count,
           path.string(), ": samples [", first, ", ", first + count,
           ") outside the set's ", info.count);
  std::vector<Eigen::Quaterniond> qs;
  for (const auto& q : info.rotation_bins)
    qs.emplace_back(q[0], q[1], q[2], q[3]);
  const RotationBins bin_set(qs);
  ReinitData data;
  data.frame = frame;
  data.z_bg = info.background_depth;
  data.rois.reserve(count);
  constexpr long kBatch = 2048;
  for (long b = 0; b < count; b += kBatch) {
    const long n = std::min(kBatch, count - b);
    for (const TrainingSample& s : reader.Read(first + b, n)) {
      data.Add(info, bin_set, s);
    }
    if (progress) progress(b + n, count);
  }
  return data;
}

namespace {

// A turn of the image by `quarter` quarter turns is this turn of the hand
// about the RoI's viewing ray (the view frame's z).
Eigen::Quaterniond QuarterTurn(int quarter) {
  return Eigen::Quaterniond(
      Eigen::AngleAxisd(quarter * M_PI / 2, Eigen::Vector3d::UnitZ()));
}

}  // namespace

void ReinitData::FillQuarterTurnBins(const RotationBins& bin_set) {
  HT_CHECK(frame == RotationFrame::kView,
           "turned RoIs need rotations in the view frame");
  quarter_bins.assign(4, bins);
  for (int q = 1; q < 4; ++q) {
    const Eigen::Quaterniond turn = QuarterTurn(q);
    for (long i = 0; i < size(); ++i) {
      quarter_bins[q][i] = bin_set.Nearest((turn * rotations[i]).normalized());
    }
  }
}

void ReinitData::AddTurnedCopies(int copies, const RotationBins& bin_set) {
  HT_CHECK(copies == 1 || copies == 2 || copies == 4,
           "turned copies must be 1, 2 or 4, got ", copies);
  HT_CHECK(frame == RotationFrame::kView,
           "turned copies need rotations in the view frame");
  const long n = size();
  for (int k = 1; k < copies; ++k) {
    const int quarter = k * 4 / copies;  // quarter turns
    const Eigen::Quaterniond turn = QuarterTurn(quarter);
    for (long i = 0; i < n; ++i) {
      DepthImage out = TurnQuarters(rois[i], quarter);
      const Eigen::Quaterniond view = FrameRotation(frame, cameras[i]);
      rois.push_back(std::move(out));
      cameras.push_back(cameras[i]);
      const Eigen::Quaterniond r = (turn * rotations[i]).normalized();
      rotations.push_back(r);
      camera_rotations.push_back((view * r).normalized());
      bins.push_back(bin_set.Nearest(r));
      wrists.push_back(view * (turn * (view.conjugate() * wrists[i])));
      proto_poses.push_back(proto_poses[i]);
    }
  }
}

}  // namespace handtrack
