#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

#include "handtrack/io/options_json.h"
#include "handtrack/track/tracker.h"

namespace handtrack {

// One handtrack-track run: what to track, with what, and where to write.
struct TrackJob {
  std::filesystem::path input;  // frames (io/frame_source.h)
  // A public dataset's layout (io/datasets/public_dataset.h; "" = a frame
  // source), its annotation file ("" = the layout's own) and NYU Kinect.
  std::string dataset;
  std::filesystem::path annotations;
  int kinect = 1;
  // Joints written in this convention (configs/joints/; "" = our 21).
  std::string joints;
  std::filesystem::path out;     // .jsonl or .h5
  std::string format = "jsonl";  // jsonl | hdf5
  std::string model;             // reinitializer file ("": the shipped one)
  std::string hand = "adult_medium";  // name in models/hands/ or .glb path
  std::string camera;                 // "": the input's, else kinect_v2
  int roi_size = 0;                   // 0: the model's
  long first = 0;                     // first frame index
  long count = 0;                     // 0: to the end
  std::string start_pose;             // pose file ("": automatic start)
  std::optional<std::filesystem::path> overlay;  // folder of PNGs
  std::optional<std::filesystem::path> video;    // mp4v file
  double video_fps = 30.0;
  bool overwrite = false;  // replace an --overlay folder this tool wrote
  bool quiet = false;
  // "online": calibrate the hand's shape on the first calibrate_frames
  // frames (track/calibration.h), freeze it, then track every frame with
  // it; "off": the hand as given.
  std::string calibrate = "off";
  long calibrate_frames = 90;
  TrackerOptions tracker;

  // Empty when valid, else what is wrong (the checks that need no file).
  std::string Validate() const;
};

// Reads and checks every input, tracks frames [first, first + count) and
// writes the results, the effective configuration (<out>.config.json, with
// the tracker options under "tracker") and the overlays / video, each
// through a temporary renamed only when the whole run succeeds. Prints the
// run's summary. Throws naming the file on bad input.
void RunTrackJob(const TrackJob& job);

}  // namespace handtrack
