// Tracks a folder of depth frames with the installed default model, hand and
// camera, and prints one line per frame: index, lost, energy and the pose.
//   track_folder FRAMES_DIR [CAMERA] [PARTICLES GENERATIONS]
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/frame_source.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s FRAMES_DIR [CAMERA] [PARTICLES GENERATIONS]\n",
                 argv[0]);
    return 2;
  }
  try {
    using namespace handtrack;
    // DataDir(): <prefix>/share/handtrack for an installed runtime.
    auto model = std::make_shared<const ReinitModel>(
        ReinitModel::Load(DataDir() / "models/reinit/default.h5"));
    const HandModel hand =
        LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
    const CameraIntrinsics camera =
        ResolveCamera(argc > 2 ? argv[2] : "kinect_v2");
    TrackerOptions options;
    options.roi.size = model->roi_size();
    options.render.backend = RenderBackend::kCpu;
    if (argc > 4) {
      options.fitter.pso.particles = std::atoi(argv[3]);
      options.fitter.pso.generations = std::atoi(argv[4]);
    }
    const FrameSource frames =
        FrameSource::Open(argv[1], model->background_depth());
    Tracker tracker(model, hand, camera, options);
    for (long i = 0; i < frames.size(); ++i) {
      const TrackResult r = tracker.Track(frames.Read(i));
      std::printf("%ld %d %.17g", i, int(r.lost),
                  r.hand_found ? r.energy : 0.0);
      for (long k = 0; k < r.pose.size(); ++k) std::printf(" %.17g", r.pose[k]);
      std::printf("\n");
    }
  } catch (const handtrack::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
