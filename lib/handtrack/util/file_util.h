#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace handtrack {

// Writes a file through an OutputFile (util/output.h): `write(tmp_path)`
// fills the temporary, which is synced and renamed into place only when it
// returns normally, so readers never see a partial file. On an exception the
// temporary is removed and the exception propagates. Creates missing parent
// directories; refuses a directory or an input of this run as the target.
void WriteFileAtomically(
    const std::filesystem::path& path,
    const std::function<void(const std::filesystem::path& tmp_path)>& write);

// The same for a folder (an OutputDirectory): `write(tmp_dir)` fills a
// fresh temporary folder beside `dir`, which then becomes `dir`. An existing
// `dir` is refused unless `overwrite`, and then replaced only if its
// manifest shows a handtrack tool wrote all of it.
void WriteDirectoryAtomically(
    const std::filesystem::path& dir, bool overwrite,
    const std::function<void(const std::filesystem::path& tmp_dir)>& write);

// Reads a whole file; throws naming the path when it cannot.
std::string ReadTextFile(const std::filesystem::path& path);

// Writes text atomically.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

// Writes bytes to `path` (typically an output's temporary) with every
// write and the close checked; throws naming `what` (default: the path).
void WriteWholeFile(const std::filesystem::path& path, const std::string& bytes,
                    const std::string& what = "");

// Throws "<what> not found: <path>" unless the path is an existing file
// ("<what> <path> is a directory, not a file" for a directory).
void CheckFileExists(const std::filesystem::path& path,
                     const std::string& what);

}  // namespace handtrack
