#pragma once

// Shared by tests of several modules: generation inputs for the coarse test
// hand seen by the shipped Kinect v2 camera, and small, fast options.

#include "handtrack/dataset/generator.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/mesh/test_hand.h"

namespace handtrack {

// Coarse test hand, kinect_v2, shipped limits and proto-poses, CPU
// renderer; `noise` selects the camera's noise model.
inline GeneratorInputs TestGeneratorInputs(int threads = 0,
                                           bool noise = false) {
  GeneratorInputs in;
  in.model = CoarseTestHand();
  in.camera = ResolveCamera("kinect_v2");
  if (noise) {
    in.noise = LoadSensorNoise(DataDir() / "configs/cameras/kinect_v2.yaml");
  }
  in.limits = DefaultJointLimits();
  in.proto_poses = DefaultProtoPoses();
  in.render.backend = RenderBackend::kCpu;
  in.render.num_threads = threads;
  return in;
}

// 32 x 32 RoIs of hands within 1.5 m; `frontal` limits rotations to 30
// degrees from palm-toward-camera (per-pixel features are not rotation
// invariant, and unit tests cannot afford the data arbitrary rotations need).
inline GeneratorOptions SmallTestOptions(bool frontal) {
  GeneratorOptions o;
  o.roi_size = 32;
  o.batch_size = 32;
  o.prior.far_depth = 1.5;
  if (frontal) o.prior.rotation_spread_deg = 30.0;
  return o;
}

// Samples [begin, end) of near-frontal 32 x 32 RoIs, labelled by proto-pose
// (the holistic classifiers' tests).
inline void MakeProtoPoseRois(long begin, long end,
                              std::vector<DepthImage>* rois,
                              std::vector<int>* labels) {
  GenerateSamples(TestGeneratorInputs(), SmallTestOptions(true), begin, end,
                  [&](long, const std::vector<TrainingSample>& samples) {
                    for (const auto& t : samples) {
                      rois->push_back(t.roi_depth);
                      labels->push_back(t.proto_pose);
                    }
                  });
}

}  // namespace handtrack
