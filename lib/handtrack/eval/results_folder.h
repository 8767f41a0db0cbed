#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace handtrack {

// A benchmark's results folder `out`, built as <out>.partial and renamed
// when complete, so that a folder named `out` always holds a finished run.
// A run killed half way leaves <out>.partial; with `resume` the next run
// continues it, provided it has the same settings (config.json).
class ResultsFolder {
 public:
  // Throws when `out` exists, or when <out>.partial exists and `resume` is
  // false.
  ResultsFolder(const std::filesystem::path& out, bool resume);

  const std::filesystem::path& out() const { return out_; }
  // Where the run writes: <out>.partial.
  const std::filesystem::path& work() const { return work_; }
  bool resume() const { return resume_; }

  // Writes `config` (the run's effective settings) to work()/config.json;
  // throws when resuming a run whose config.json differs.
  void WriteConfig(const nlohmann::json& config) const;

  // Writes work()/results.json: {"benchmark", "config", key: entries,
  // "seconds"}.
  void WriteResults(const std::string& benchmark, const nlohmann::json& config,
                    const std::string& key, const nlohmann::json& entries,
                    double seconds) const;

  // Creates work(), runs `body`, which fills it, then renames work() to
  // out(). If `body` throws and work() did not exist before (a fresh run),
  // nothing is left behind.
  void Write(const std::function<void()>& body) const;

 private:
  std::filesystem::path out_, work_;
  bool resume_ = false;
};

}  // namespace handtrack
