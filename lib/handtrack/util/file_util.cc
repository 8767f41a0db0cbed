#include "handtrack/util/file_util.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "handtrack/util/error.h"

namespace handtrack {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path&)>& write) {
  static std::atomic<long> counter{0};
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  // Keep the extension last: some writers (OpenCV) pick the format from it.
  fs::path tmp = path;
  tmp.replace_filename(StrCat(".", path.stem().string(), ".tmp", getpid(), "_",
                              counter++, path.extension().string()));
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    HT_THROW("cannot write ", path.string(), ": rename failed");
  }
}

void WriteDirectoryAtomically(
    const fs::path& dir, const std::function<void(const fs::path&)>& write) {
  static std::atomic<long> counter{0};
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path());
  fs::path tmp = dir;
  tmp.replace_filename(
      StrCat(".", dir.filename().string(), ".tmp", getpid(), "_", counter++));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    write(tmp);
    fs::remove_all(dir);
    fs::rename(tmp, dir);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) HT_THROW("cannot open ", path.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void WriteTextFile(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) HT_THROW("cannot open ", tmp.string(), " for writing");
    out << text;
    out.close();
    if (!out) HT_THROW("cannot write ", tmp.string());
  });
}

void CheckFileExists(const fs::path& path, const std::string& what) {
  if (!fs::is_regular_file(path)) {
    HT_THROW(what, " not found: ", path.string());
  }
}

}  // namespace handtrack
