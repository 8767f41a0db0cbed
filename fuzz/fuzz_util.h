#pragma once

// Shared by the libFuzzer targets: loaders take paths, so each input is
// written to a scratch file under /dev/shm (one folder per process) and the
// loader is called on it. A loader throwing is the expected way to reject
// an input; crashes, sanitizer reports, leaks, huge allocations and
// timeouts are findings (docs/reliability.md).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace handtrack::fuzz {

// /dev/shm/handtrack-fuzz-<pid>/, created on first use.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::path("/dev/shm") /
                              ("handtrack-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes bytes to ScratchDir() / name and returns the path.
inline std::filesystem::path WriteScratch(const std::string& name,
                                          std::string_view bytes) {
  const std::filesystem::path path = ScratchDir() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  out.close();
  if (!out) std::abort();  // the scratch file system is full: not a finding
  return path;
}

inline std::string_view Bytes(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs the loader; exceptions are its way to reject bad input.
template <typename Fn>
void Run(Fn&& fn) {
  try {
    fn();
  } catch (const std::exception&) {
  }
}

}  // namespace handtrack::fuzz
