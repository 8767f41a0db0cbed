#include "handtrack/eval/results_folder.h"

#include <fstream>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {

namespace fs = std::filesystem;
using nlohmann::json;

ResultsFolder::ResultsFolder(const fs::path& out, bool resume)
    : out_(out), work_(out.string() + ".partial"), resume_(resume) {
  if (fs::exists(out_)) {
    HT_THROW(out_.string(),
             ": results folder exists; choose another --out or remove it");
  }
  if (fs::exists(work_) && !resume_) {
    HT_THROW(work_.string(),
             ": an interrupted run is there; add --resume to continue it or "
             "remove it");
  }
}

void ResultsFolder::WriteConfig(const json& config) const {
  const fs::path path = work_ / "config.json";
  if (resume_ && fs::exists(path)) {
    std::ifstream in(path);
    const json old = json::parse(in, nullptr, false);
    if (old != config) {
      HT_THROW(path.string(),
               ": the interrupted run had other settings; remove ",
               work_.string(), " to start afresh");
    }
  }
  WriteTextFile(path, config.dump(2) + "\n");
}

void ResultsFolder::Write(const std::function<void()>& body) const {
  const bool existed = fs::exists(work_);
  try {
    fs::create_directories(work_);
    body();
  } catch (...) {
    if (!existed) {
      std::error_code ignored;
      fs::remove_all(work_, ignored);
    }
    throw;
  }
  fs::rename(work_, out_);
}

void ResultsFolder::WriteResults(const std::string& benchmark,
                                 const nlohmann::json& config,
                                 const std::string& key,
                                 const nlohmann::json& entries,
                                 double seconds) const {
  WriteTextFile(work_ / "results.json", nlohmann::json{{"benchmark", benchmark},
                                                       {"config", config},
                                                       {key, entries},
                                                       {"seconds", seconds}}
                                                .dump(2) +
                                            "\n");
}

}  // namespace handtrack
