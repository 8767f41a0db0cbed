#include "handtrack/util/file_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "handtrack/util/error.h"
#include "handtrack/util/output.h"

namespace handtrack {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path&)>& write) {
  OutputFile out(path);
  write(out.temporary());
  out.Commit();
}

void WriteDirectoryAtomically(
    const fs::path& dir, bool overwrite,
    const std::function<void(const fs::path&)>& write) {
  OutputDirectory out(dir, overwrite);
  write(out.temporary());
  out.Commit();
}

std::string ReadTextFile(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    HT_THROW("cannot read ", path.string(), ": it is a directory, not a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) HT_THROW("cannot open ", path.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void WriteTextFile(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    WriteWholeFile(tmp, text, path.string());
  });
}

void WriteWholeFile(const fs::path& path, const std::string& bytes,
                    const std::string& what) {
  const std::string name = what.empty() ? path.string() : what;
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) HT_THROW("cannot write ", name, ": ", std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      close(fd);
      HT_THROW("cannot write ", name, ": ", std::strerror(err));
    }
    done += size_t(n);
  }
  if (close(fd) != 0) {
    HT_THROW("cannot write ", name, ": ", std::strerror(errno));
  }
}

void CheckFileExists(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    HT_THROW(what, " ", path.string(), " is a directory, not a file");
  }
  if (!fs::is_regular_file(path, ec)) {
    HT_THROW(what, " not found: ", path.string());
  }
}

}  // namespace handtrack
