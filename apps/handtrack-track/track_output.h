#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "handtrack/track/tracker.h"

namespace handtrack {

// The tool's per-frame results (docs/tracking.md): JSON lines, or one HDF5
// file of format "handtrack.track".
inline constexpr char kTrackFormat[] = "handtrack.track";
inline constexpr int kTrackVersion = 1;

// One frame's JSON line: frame (index in the input), id, lost, hand_found,
// reason, pose and joints (null without a pose), energy and confidence
// (null without a pose), roi (the box, null without a hand) and timings_ms.
// `joints` is the number of joints a result with a pose carries (21, or a
// dataset convention's count: --joints).
nlohmann::ordered_json TrackResultJson(long frame, const std::string& id,
                                       const TrackResult& result,
                                       long joints = 21);

// Receives the results frame by frame and writes them to `path` (a
// temporary name: the caller renames it to `target`, which errors name) by
// Close(); every write is checked.
class TrackWriter {
 public:
  virtual ~TrackWriter() = default;
  virtual void Add(long frame, const std::string& id,
                   const TrackResult& result) = 0;
  virtual void Close() = 0;

  // format "jsonl" or "hdf5"; `config_json` is stored with HDF5 files.
  static std::unique_ptr<TrackWriter> Create(const std::string& format,
                                             const std::filesystem::path& path,
                                             const std::string& target,
                                             const std::string& config_json,
                                             long joints = 21);
};

}  // namespace handtrack
