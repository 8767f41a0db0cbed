#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "handtrack/geometry/box.h"
#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"
#include "handtrack/reinit/segmenter.h"
#include "handtrack/render/depth_renderer.h"

namespace handtrack {

// The paper's hand region-of-interest extraction ("Region of Interest (RoI)
// extraction", Fig. 3): from a rough 3D hand location x_hat, the hand/arm
// segmenter is applied to the pixels within a 3D radius r1 of x_hat; the
// window of maximal accumulated hand probability gives the hand position x;
// the frame is resampled (nearest neighbour) to S x S pixels over a square
// box B about x, and pixels farther than r2 < r1 from x become z_bg. Arm
// pixels are kept on purpose (the hand model has a forearm). See
// docs/roi.md for the choices below.
struct RoiOptions {
  int size = 64;                // S: the tile is S x S pixels (64 or 128)
  double search_radius = 0.30;  // r1, metres: 3D search radius about x_hat
  double keep_radius = 0.20;    // r2 < r1, metres: farther pixels become z_bg
  // Side of the window of accumulated hand probability, metres, in the
  // camera's x-y plane (the paper's 20 cm x 20 cm).
  double window = 0.20;
  // The window's depth extent: points within +-this of its centre, metres.
  double window_depth = 0.20;
  // Metric half side of the box B about x, projected at x's depth. Hand
  // pixels reach up to about 0.13 m (median 0.10 m) from the hand's
  // centroid along x or y, and training tiles (tight hand box + up to
  // 10 px per side, squared) span 0.13-0.27 m (median 0.22 m): 0.12 m
  // keeps the whole hand and a rim of forearm at a similar scale.
  double box_half_size = 0.12;
  int localize_stride = 2;  // pixels: segmenter evaluated every n-th pixel
  int detect_stride = 6;    // pixels: the whole-frame detector's grid
  // When no window of the detect_stride grid reaches min_hand_mass, the
  // detector tries again on this finer grid (0: no second try). Small or
  // far hands (under about 200 pixels, a few cells of the coarse grid)
  // look like arm or nothing to the segmenter there (docs/roi.md).
  int detect_fine_stride = 3;
  // Pixels with no more hand probability than this add nothing to the
  // window (the segmenter calls them arm): the forearm's many uncertain
  // pixels would otherwise pull x toward the wrist. 0: the paper's plain
  // sum.
  double min_probability = 0.5;
  // Below this accumulated hand probability no hand is found. Units: m^2
  // of fronto-parallel surface (each evaluated pixel weighs its hand
  // probability times stride^2 times its footprint z^2 / (fx fy)), so the
  // threshold does not depend on the depth or the camera. A frontal adult
  // hand is about 0.012 m^2; found hands typically hold 0.001-0.01 m^2, a
  // wall or floor (after the protrusion test) under 0.0001 m^2.
  double min_hand_mass = 0.0005;
  // The tracker multiplies min_hand_mass by the square of its shape's size
  // against its model's (HandSizeRatio in track/tracker.h), so a hand
  // calibrated to 0.7 of the model is held to half the mass. (Scaling by
  // the model's own size against adult_medium as well flipped the child's
  // FINGERPAINT poses sequence into its turned-over mode, 72 % -> 0 %;
  // docs/roi.md.) false: the fixed threshold.
  bool scale_with_hand = true;
  // Localizing about a known x_hat (the tracked hand, or the one detection
  // just found at min_hand_mass), a window of min_hand_mass times this is
  // enough, so a hand seen the frame before is not lost because it turned
  // edge-on or is small. 0.5 since 2026-12-20: with the shape-varied
  // reinitializer small foreign hands were found on 99.1 % of frames
  // instead of 92.6 %, and the child's FINGERPAINT sequences no longer keep
  // their turned-over fits at it (with the one-hand model they did:
  // combined 51 -> 0 %; docs/roi.md). 1: the threshold everywhere.
  double track_mass_fraction = 0.5;
  // Fewer valid pixels (full resolution, before the protrusion test)
  // within r1 of x_hat: no hand.
  int min_pixels = 50;
  // Foreground test: a pixel counts when at least `protrusion_fraction` of
  // the chords through it between opposite points of a ring of metric
  // radius `protrusion_radius` pass more than `protrusion_depth` behind it
  // (invalid points count as far). Walls, tables and other large surfaces
  // fail at any tilt; a hand or arm held in front of them passes.
  double protrusion_radius = 0.15;    // metres
  double protrusion_depth = 0.10;     // metres
  double protrusion_fraction = 0.55;  // in (0, 1]
  // Localization too ignores pixels that fail the protrusion test (else
  // a wall or table within r1 of x_hat outweighs the hand: the segmenter,
  // trained on hands and arms only, calls flat surfaces hand).
  bool localize_protrusion = true;
  // Not in the paper: before the tile is sampled, invalid pixels of the
  // box (at full resolution) with at least fill_min_neighbours valid ones
  // among their 8 neighbours take the median of those, fill_passes times
  // (FillDepthHoles). Depth sensors lose pixels inside the hand and, most,
  // on its silhouette; each costs the golden energy tau at every pose near
  // the truth and pulls fits towards smaller silhouettes. One pass with 3
  // neighbours fills dropouts and restores a one-pixel rim of edge
  // (docs/roi.md has the measurements). 0 passes: off.
  int fill_passes = 1;
  int fill_min_neighbours = 3;

  // Empty when valid, else what is wrong.
  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("size", self.size);
    v("search_radius", self.search_radius);
    v("keep_radius", self.keep_radius);
    v("window", self.window);
    v("window_depth", self.window_depth);
    v("box_half_size", self.box_half_size);
    v("localize_stride", self.localize_stride);
    v("detect_stride", self.detect_stride);
    v("detect_fine_stride", self.detect_fine_stride);
    v("min_probability", self.min_probability);
    v("min_hand_mass", self.min_hand_mass);
    v("scale_with_hand", self.scale_with_hand);
    v("track_mass_fraction", self.track_mass_fraction);
    v("min_pixels", self.min_pixels);
    v("protrusion_radius", self.protrusion_radius);
    v("protrusion_depth", self.protrusion_depth);
    v("protrusion_fraction", self.protrusion_fraction);
    v("localize_protrusion", self.localize_protrusion);
    v("fill_passes", self.fill_passes);
    v("fill_min_neighbours", self.fill_min_neighbours);
  }
};

// An extracted RoI, or why there is none.
struct Roi {
  bool found = false;
  // Why not found, e.g. "no valid depth", "no hand near x_hat: ...".
  std::string reason;
  // The rough location the search started from (given, or detected).
  Eigen::Vector3d x_hat = Eigen::Vector3d::Zero();
  // x: the hand position, camera frame, metres: the probability-weighted
  // mean of the points in the window about it (mean shift started from the
  // window of maximal mass).
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Box2d box;  // B: square, pixel-edge coordinates of the full frame
  // S x S, metres: nearest-neighbour resampling of B (as CropNearest);
  // z_bg outside the frame, where invalid, and farther than r2 from x.
  DepthImage tile;
  // The same without the dropout filling (RoiOptions::fill_passes): what
  // the reinitializer was trained on (equal to `tile` when filling is off).
  DepthImage unfilled_tile;
  double hand_mass = 0.0;  // accumulated hand probability of the window, m^2
  long search_pixels = 0;  // valid pixels within r1 of x_hat (full resolution)

  // The view the renderer must use to render into this tile:
  // {camera, box, S, S}. Throws if not found.
  RenderView View(const CameraIntrinsics& camera) const;
};

// Extracts the hand RoI of one depth frame (metres; 0, negative, NaN,
// infinite, beyond camera.max_depth or >= z_bg count as invalid; the frame
// is not modified). With x_hat (camera frame, metres), localizes around it.
// Without, first detects the hand over the whole frame: the segmenter runs
// on a detect_stride grid (then, if that finds nothing, the
// detect_fine_stride grid) of the pixels that pass the protrusion test, the
// strongest window gives x_hat, then it localizes around that.
// Never throws for frames without a hand (found = false with a reason);
// throws handtrack::Error on invalid options, a non-finite x_hat or a frame
// whose size differs from the camera's. The segmenter runs on up to
// `num_threads` threads (0 = all cores); the result does not depend on it.
Roi ExtractRoi(const DepthImage& frame, const CameraIntrinsics& camera,
               const SegmenterForest& segmenter, float z_bg,
               const std::optional<Eigen::Vector3d>& x_hat,
               const RoiOptions& options = RoiOptions(), int num_threads = 1);

}  // namespace handtrack
