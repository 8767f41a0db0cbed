#pragma once

#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"
#include "handtrack/reinit/segmenter.h"
#include "handtrack/util/logging.h"

namespace handtrack {

// Trains the hand/arm segmenter on full frames with their part labels
// (hand = label >= palm, arm = forearm; background pixels are not sampled).
// The focal length is the camera's, in pixels.
SegmenterForest TrainSegmenter(const std::vector<DepthImage>& frames,
                               const std::vector<LabelImage>& labels,
                               const CameraIntrinsics& camera, float z_bg,
                               const SegmenterOptions& options,
                               const ProgressFn& progress = nullptr);

}  // namespace handtrack
