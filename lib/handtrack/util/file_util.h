#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace handtrack {

// Writes a file through a temporary name in the same directory and renames
// it into place only when `write(tmp_path)` returns normally, so readers
// never see a partial file. On an exception the temporary is removed and the
// exception propagates. Creates missing parent directories.
void WriteFileAtomically(
    const std::filesystem::path& path,
    const std::function<void(const std::filesystem::path& tmp_path)>& write);

// The same for a directory: `write(tmp_dir)` fills a fresh temporary
// directory beside `dir`, which then replaces `dir` (an existing one is
// removed); on an exception the temporary directory is removed.
void WriteDirectoryAtomically(
    const std::filesystem::path& dir,
    const std::function<void(const std::filesystem::path& tmp_dir)>& write);

// Reads a whole file; throws naming the path when it cannot.
std::string ReadTextFile(const std::filesystem::path& path);

// Writes text atomically.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

// Throws "<what> not found: <path>" unless the path is an existing file.
void CheckFileExists(const std::filesystem::path& path,
                     const std::string& what);

}  // namespace handtrack
