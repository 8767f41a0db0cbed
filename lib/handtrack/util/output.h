#pragma once

// The one output discipline of every handtrack tool (docs/reliability.md).
//
// An output is written under a temporary name beside its target, checked,
// synced and renamed into place only when the whole write succeeded; on any
// failure (an exception, SIGINT, SIGTERM, SIGHUP) the temporary is removed,
// and temporaries a killed process left behind are removed by the next run
// that writes beside them. A target is refused before any work when it is an
// input of the same run, an existing directory where a file is expected, or
// an existing file where a folder is expected; an existing folder is
// replaced only with `overwrite` and only when a manifest shows that a
// handtrack tool wrote everything in it.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace handtrack {

// The tool named in folder manifests (RunTool sets it).
void SetOutputToolName(const std::string& name);

// Paths this run reads: outputs refuse them. Registering a path that does
// not exist is harmless.
void RegisterInput(const std::filesystem::path& path);
void ClearRegisteredInputs();  // for tests

// Throws naming `target` unless it may be written as a file: not an
// existing directory, not an input of this run.
void CheckOutputFile(const std::filesystem::path& target);
// Throws naming `target` unless it may become an output folder: not an
// existing file, not an input; an existing folder only with `overwrite`
// and a manifest that lists everything in it.
void CheckOutputDirectory(const std::filesystem::path& target, bool overwrite);

// The manifest file a committed output folder holds.
inline constexpr char kOutputManifest[] = ".handtrack-output.json";

// A file written through a temporary name. The destructor removes the
// temporary unless Commit() succeeded.
class OutputFile {
 public:
  // Checks the target (CheckOutputFile), creates its parent directories
  // and removes stale temporaries of dead processes beside it.
  explicit OutputFile(const std::filesystem::path& target);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::filesystem::path& target() const;
  // The path to write to; it keeps the target's extension (some writers
  // choose the format by it). Nothing exists there until the caller writes.
  const std::filesystem::path& temporary() const;
  // fsyncs the temporary, renames it to the target and fsyncs the folder.
  // Throws (and removes the temporary) when any step fails.
  void Commit();
  // Removes the temporary now.
  void Abort();

 private:
  friend class OutputSet;
  // Commit's steps: the checks and syncs (may throw), the rename, and the
  // folder's sync. OutputSet runs every output's Prepare before any
  // Publish, so that the renames follow one another with no sync between.
  void Prepare();
  void Publish();
  void Finish();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A folder written as a whole: the caller fills temporary(), Commit() adds
// the manifest, syncs and swaps it into place.
class OutputDirectory {
 public:
  // Checks the target (CheckOutputDirectory) and creates the temporary.
  OutputDirectory(const std::filesystem::path& target, bool overwrite);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  const std::filesystem::path& target() const;
  const std::filesystem::path& temporary() const;
  void Commit();
  void Abort();

 private:
  friend class OutputSet;
  // As OutputFile's: manifest, syncs and checks; the swap into place; the
  // removal of the folder it replaced and the parent's sync.
  void Prepare();
  void Publish();
  void Finish();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Several outputs of one run that appear together: each file is written to
// its temporary, and CommitAll() renames them all only after every one has
// been written and synced. The renames then run back to back, so a kill -9
// can leave some of the outputs without the others only in the few
// microseconds between them (rename(2) cannot move several names at once).
class OutputSet {
 public:
  // Adds a file output; the returned reference stays valid.
  OutputFile& AddFile(const std::filesystem::path& target);
  OutputDirectory& AddDirectory(const std::filesystem::path& target,
                                bool overwrite);
  void CommitAll();

 private:
  std::vector<std::unique_ptr<OutputFile>> files_;
  std::vector<std::unique_ptr<OutputDirectory>> dirs_;
};

// Many files of one run into a folder that may hold other files (render's
// --output-dir): each is written under Stage(name) in a staging folder
// beside `dir`, and Commit() syncs them and moves them all into `dir`
// (made if missing). Until then `dir` is untouched; on failure or a signal
// the staging folder goes.
class StagedOutputs {
 public:
  explicit StagedOutputs(const std::filesystem::path& dir);
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  // Checks dir / name (CheckOutputFile) and returns where to write it.
  std::filesystem::path Stage(const std::string& name);
  void Commit();

 private:
  std::filesystem::path dir_;
  std::unique_ptr<OutputDirectory> staging_;
  std::vector<std::string> names_;
};

// Removes handtrack temporaries (".NAME.tmpPID@HOST_N...") that a process of
// this host which no longer runs left in `dir`; returns their paths.
std::vector<std::filesystem::path> RemoveStaleTemporaries(
    const std::filesystem::path& dir);

// Checks up front that a file can be created at `target` (its folder exists
// or can be made, and is writable), so that a long run does not fail at its
// end. Creates nothing that it leaves behind but the missing folders.
void CheckWritable(const std::filesystem::path& target,
                   const std::string& what);

// fsyncs a written file; throws naming it when that fails.
void SyncFile(const std::filesystem::path& path);

}  // namespace handtrack
