#pragma once

#include <cstdint>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"
#include "handtrack/track/tracker.h"

namespace handtrack {

// An 8-bit RGB image, interleaved, row-major.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
};

// A frame's overlay for people (docs/tracking.md), camera-sized: the depth
// in false colour; the outline of `rendered` (the fitted pose rendered into
// the full frame; pixels < z_bg are covered; may be null) in white; the 21
// keypoints projected by `camera` with the bones between them coloured per
// digit (dimmed when the frame is lost); and the RoI box, green when
// tracked, red when lost. A frame of another size than the camera's is
// pasted top-left and cropped, without the model.
RgbImage DrawOverlay(const DepthImage& frame, const DepthImage* rendered,
                     const TrackResult& result, const CameraIntrinsics& camera,
                     float z_bg);

}  // namespace handtrack
