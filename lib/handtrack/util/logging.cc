#include "handtrack/util/logging.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>

namespace handtrack {
namespace {
std::atomic<int>& MinLevel() {
  static std::atomic<int> level{static_cast<int>(LogLevel::kInfo)};
  return level;
}
const char* Prefix(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "";
}
}  // namespace

void SetMinLogLevel(LogLevel level) { MinLevel() = static_cast<int>(level); }

void Log(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < MinLevel()) return;
  std::fprintf(stderr, "%s: %s\n", Prefix(level), message.c_str());
}

ProgressFn MakeConsoleProgress(const std::string& label,
                               double min_interval_s) {
  struct State {
    std::mutex mutex;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point last{};
  };
  auto state = std::make_shared<State>();
  return [label, min_interval_s, state](long done, long total) {
    std::lock_guard<std::mutex> lock(state->mutex);
    const auto now = std::chrono::steady_clock::now();
    const double since =
        std::chrono::duration<double>(now - state->last).count();
    if (done < total && since < min_interval_s) return;
    state->last = now;
    const double pct = total > 0 ? 100.0 * done / total : 100.0;
    const double elapsed =
        std::chrono::duration<double>(now - state->start).count();
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    std::fprintf(stderr, "%s: %3.0f%% (%ld/%ld) %.1f/s, %.0f s left\n",
                 label.c_str(), pct, done, total, rate, eta);
  };
}

}  // namespace handtrack
