#include "handtrack/util/output.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>

#include "handtrack/util/error.h"

namespace handtrack {
namespace fs = std::filesystem;

namespace {

// ---- Process state -------------------------------------------------------

std::mutex& StateMutex() {
  static std::mutex m;
  return m;
}
std::string& ToolName() {
  static std::string name = "handtrack";
  return name;
}
std::vector<fs::path>& Inputs() {
  static std::vector<fs::path> inputs;
  return inputs;
}

std::string HostTag() {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) return "host";
  std::string tag;
  for (const char* c = host; *c && tag.size() < 32; ++c) {
    if (std::isalnum(static_cast<unsigned char>(*c)) || *c == '-') tag += *c;
  }
  return tag.empty() ? "host" : tag;
}

const std::string& Host() {
  static const std::string host = HostTag();
  return host;
}

// A path as it will be compared: absolute, normal, links resolved where it
// exists.
fs::path Normal(const fs::path& p) {
  std::error_code ec;
  fs::path n = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : n;
}

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  return Normal(a) == Normal(b);
}

// Is `inner` equal to or inside `outer`?
bool Within(const fs::path& inner, const fs::path& outer) {
  const fs::path i = Normal(inner), o = Normal(outer);
  auto oi = o.begin(), ii = i.begin();
  for (; oi != o.end(); ++oi, ++ii) {
    if (oi->empty()) continue;  // trailing separator
    if (ii == i.end() || *ii != *oi) return false;
  }
  return true;
}

void CheckNotInput(const fs::path& target, bool directory) {
  std::lock_guard<std::mutex> lock(StateMutex());
  for (const auto& input : Inputs()) {
    if (SameFile(target, input) || (directory && Within(input, target))) {
      HT_THROW("refusing to write ", target.string(),
               ": it is an input of this run (", input.string(),
               "); choose another output");
    }
  }
}

// ---- Signal clean-up ------------------------------------------------------

// Temporaries to remove when a signal ends the process. Slots hold
// heap-allocated C strings, set and cleared under StateMutex(); the handler
// only reads them.
constexpr int kSlots = 256;
struct Slot {
  std::atomic<const char*> path{nullptr};
  std::atomic<bool> directory{false};
};
Slot g_slots[kSlots];

// Removes a tree with system calls only (async-signal-safe). Entries
// removed while a directory is read can make the read skip others, and the
// process's other threads may still be writing into it: each folder is read
// again until it can be removed (a few passes at most).
void RemoveTreeRaw(int parent, const char* name, int depth) {
  if (unlinkat(parent, name, 0) == 0 || depth > 32) return;
  const int fd = openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW);
  if (fd < 0) return;
  alignas(8) char buffer[4096];
  for (int pass = 0; pass < 16; ++pass) {
    lseek(fd, 0, SEEK_SET);
    for (;;) {
      const long n = syscall(SYS_getdents64, fd, buffer, sizeof(buffer));
      if (n <= 0) break;
      for (long off = 0; off < n;) {
        struct Entry {
          uint64_t ino;
          int64_t off;
          unsigned short reclen;
          unsigned char type;
          char name[1];
        };
        const Entry* e = reinterpret_cast<const Entry*>(buffer + off);
        off += e->reclen;
        if (std::strcmp(e->name, ".") == 0 || std::strcmp(e->name, "..") == 0)
          continue;
        RemoveTreeRaw(fd, e->name, depth + 1);
      }
    }
    if (unlinkat(parent, name, AT_REMOVEDIR) == 0) break;
  }
  close(fd);
}

extern "C" void RemoveTemporariesOnSignal(int sig) {
  for (auto& slot : g_slots) {
    const char* p = slot.path.load();
    if (!p) continue;
    if (slot.directory.load()) {
      RemoveTreeRaw(AT_FDCWD, p, 0);
    } else {
      unlink(p);
    }
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

void InstallSignalHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction old {};
      sigaction(sig, nullptr, &old);
      // Leave a signal the parent ignores (nohup) ignored.
      if (old.sa_handler == SIG_IGN) continue;
      struct sigaction action {};
      action.sa_handler = RemoveTemporariesOnSignal;
      sigemptyset(&action.sa_mask);
      sigaction(sig, &action, nullptr);
    }
  });
}

int Register(const fs::path& tmp, bool directory) {
  InstallSignalHandlers();
  const std::string absolute = fs::absolute(tmp).string();
  std::lock_guard<std::mutex> lock(StateMutex());
  for (int i = 0; i < kSlots; ++i) {
    if (g_slots[i].path.load() == nullptr) {
      g_slots[i].directory = directory;
      g_slots[i].path = strdup(absolute.c_str());
      return i;
    }
  }
  return -1;  // more than kSlots at once: removed on failure, not on a signal
}

void Unregister(int slot) {
  if (slot < 0) return;
  std::lock_guard<std::mutex> lock(StateMutex());
  const char* p = g_slots[slot].path.exchange(nullptr);
  free(const_cast<char*>(p));
}

// Is `path` inside a temporary folder of this process? Files written there
// need no rename of their own, nor a sync (the folder's Commit syncs it).
bool InsideTemporaryDirectory(const fs::path& path) {
  const std::string p = fs::absolute(path).lexically_normal().string();
  for (const auto& slot : g_slots) {
    if (!slot.directory.load()) continue;
    const char* d = slot.path.load();
    if (!d) continue;
    const size_t n = std::strlen(d);
    if (p.size() > n && p.compare(0, n, d) == 0 && p[n] == '/') return true;
  }
  return false;
}

// Removes stale temporaries beside `dir`'s files once per process.
void RemoveStaleTemporariesOnce(const fs::path& dir) {
  static std::mutex m;
  static std::set<std::string> scanned;
  const std::string key = fs::absolute(dir).lexically_normal().string();
  {
    std::lock_guard<std::mutex> lock(m);
    if (!scanned.insert(key).second) return;
  }
  RemoveStaleTemporaries(dir);
}

// ---- Names ----------------------------------------------------------------

std::string TemporaryName(const fs::path& target, bool directory) {
  static std::atomic<long> counter{0};
  const std::string tag = StrCat(".tmp", getpid(), "@", Host(), "_", counter++);
  if (directory) return StrCat(".", target.filename().string(), tag);
  // Keep the extension last: some writers (OpenCV) pick the format from it.
  return StrCat(".", target.stem().string(), tag, target.extension().string());
}

fs::path Parent(const fs::path& target) {
  return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

void SyncPath(const fs::path& path, bool directory) {
  const int fd =
      open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) HT_THROW("cannot open ", path.string(), ": ", strerror(errno));
  const int rc = fsync(fd);
  const int err = errno;
  close(fd);
  // Some file systems cannot sync a folder; that is not a write failure.
  if (rc != 0 && !(directory && (err == EINVAL || err == EROFS))) {
    HT_THROW("cannot write ", path.string(), ": ", strerror(err));
  }
}

// Syncs the file system that holds `dir` (one call for a folder of many
// files); reports write-back errors.
void SyncTree(const fs::path& dir) {
  const int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) HT_THROW("cannot open ", dir.string(), ": ", strerror(errno));
  const int rc = syncfs(fd);
  const int err = errno;
  close(fd);
  if (rc != 0) HT_THROW("cannot write ", dir.string(), ": ", strerror(err));
}

// ---- Manifests ------------------------------------------------------------

std::vector<std::string> ListTree(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).generic_string();
    if (rel == kOutputManifest) continue;
    files.push_back(e.is_directory() ? rel + "/" : rel);
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

void WriteManifest(const fs::path& dir) {
  const std::vector<std::string> files = ListTree(dir);
  std::string text =
      StrCat("{\n  \"format\": \"handtrack.output\",\n",
             "  \"tool\": ", JsonString(ToolName()), ",\n", "  \"files\": [");
  for (size_t i = 0; i < files.size(); ++i) {
    text += StrCat(i ? ",\n    " : "\n    ", JsonString(files[i]));
  }
  text += files.empty() ? "]\n}\n" : "\n  ]\n}\n";
  const fs::path path = dir / kOutputManifest;
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) HT_THROW("cannot write ", path.string());
}

// The entries a manifest lists (quoted strings after "files"); empty when
// it is missing or not a handtrack manifest.
std::set<std::string> ReadManifest(const fs::path& dir, bool* found) {
  std::ifstream in(dir / kOutputManifest, std::ios::binary);
  *found = false;
  std::set<std::string> files;
  if (!in) return files;
  const std::string text((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
  if (text.find("\"handtrack.output\"") == std::string::npos) return files;
  const size_t start = text.find("\"files\"");
  if (start == std::string::npos) return files;
  *found = true;
  static const std::regex quoted("\"((?:[^\"\\\\]|\\\\.)*)\"");
  const std::string rest = text.substr(start + 7);
  for (std::sregex_iterator it(rest.begin(), rest.end(), quoted), end;
       it != end; ++it) {
    std::string s = (*it)[1];
    std::string unescaped;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '\\' && i + 1 < s.size()) ++i;
      unescaped += s[i];
    }
    files.insert(unescaped);
  }
  return files;
}

}  // namespace

// ---- Public -----------------------------------------------------------------

void SetOutputToolName(const std::string& name) {
  std::lock_guard<std::mutex> lock(StateMutex());
  ToolName() = name;
}

void RegisterInput(const fs::path& path) {
  if (path.empty()) return;
  std::lock_guard<std::mutex> lock(StateMutex());
  Inputs().push_back(path);
}

void ClearRegisteredInputs() {
  std::lock_guard<std::mutex> lock(StateMutex());
  Inputs().clear();
}

void CheckOutputFile(const fs::path& target) {
  if (target.empty()) HT_THROW("empty output path");
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    HT_THROW("cannot write ", target.string(),
             ": it is a directory (give a file name)");
  }
  if (fs::exists(target, ec) && !fs::is_regular_file(target, ec)) {
    HT_THROW("cannot write ", target.string(), ": not a regular file");
  }
  CheckNotInput(target, false);
}

void CheckOutputDirectory(const fs::path& target, bool overwrite) {
  if (target.empty()) HT_THROW("empty output path");
  CheckNotInput(target, true);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target, ec))) return;
  if (!fs::is_directory(target, ec)) {
    HT_THROW("cannot write folder ", target.string(),
             ": a file of that name exists");
  }
  if (!overwrite) {
    HT_THROW(target.string(),
             " exists; choose another output or pass --overwrite to "
             "replace a folder this tool wrote");
  }
  bool found = false;
  const std::set<std::string> listed = ReadManifest(target, &found);
  if (!found) {
    HT_THROW("refusing to replace ", target.string(), ": it has no ",
             kOutputManifest,
             ", so it was not written by a handtrack tool; remove it "
             "yourself or choose another output");
  }
  for (const auto& entry : ListTree(target)) {
    if (!listed.count(entry)) {
      HT_THROW("refusing to replace ", target.string(), ": it holds ", entry,
               ", which the tool did not write; move it away or choose "
               "another output");
    }
  }
}

std::vector<fs::path> RemoveStaleTemporaries(const fs::path& dir) {
  std::vector<fs::path> removed;
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  if (ec) return removed;
  static const std::regex pattern(
      R"(^\..*\.(tmp|old)([0-9]+)@([A-Za-z0-9-]+)_[0-9]+(\..*)?$)");
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    std::smatch m;
    if (!std::regex_match(name, m, pattern)) continue;
    if (m[3].str() != Host()) continue;
    const long pid = std::stol(m[2].str());
    if (pid == getpid() || kill(pid_t(pid), 0) == 0 || errno != ESRCH) {
      continue;
    }
    std::error_code rm;
    fs::remove_all(it->path(), rm);
    if (!rm) removed.push_back(it->path());
  }
  return removed;
}

void CheckWritable(const fs::path& target, const std::string& what) {
  if (target.empty()) HT_THROW(what, ": empty path");
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    HT_THROW(what, " ", target.string(), " is a directory (give a file name)");
  }
  fs::path dir = fs::absolute(Parent(target));
  while (!fs::exists(dir, ec) && dir.has_parent_path() &&
         dir != dir.parent_path()) {
    dir = dir.parent_path();
  }
  if (!fs::is_directory(dir, ec)) {
    HT_THROW(what, " ", target.string(), ": cannot create it, ", dir.string(),
             " is not a directory");
  }
  // Try it: permissions alone do not tell (root, read-only mounts, /proc).
  const fs::path probe = dir / TemporaryName(target, false);
  const int fd = open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    HT_THROW(what, " ", target.string(), ": cannot write in ", dir.string(),
             " (", strerror(errno), ")");
  }
  close(fd);
  unlink(probe.c_str());
  CheckNotInput(target, false);
}

void SyncFile(const fs::path& path) { SyncPath(path, false); }

// ---- OutputFile -------------------------------------------------------------

struct OutputFile::Impl {
  fs::path target, tmp;
  bool nested = false;  // inside a temporary folder of this process
  int slot = -1;
  bool done = false;
};

OutputFile::OutputFile(const fs::path& target) : impl_(new Impl) {
  CheckOutputFile(target);
  impl_->target = target;
  const fs::path parent = Parent(target);
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    HT_THROW("cannot write ", target.string(), ": cannot create ",
             parent.string(), " (", ec.message(), ")");
  }
  impl_->nested = InsideTemporaryDirectory(target);
  if (!impl_->nested) RemoveStaleTemporariesOnce(parent);
  impl_->tmp = parent / TemporaryName(target, false);
  impl_->slot = Register(impl_->tmp, false);
}

OutputFile::~OutputFile() {
  if (impl_) Abort();
}

const fs::path& OutputFile::target() const { return impl_->target; }
const fs::path& OutputFile::temporary() const { return impl_->tmp; }

void OutputFile::Abort() {
  if (impl_->done) return;
  std::error_code ec;
  fs::remove_all(impl_->tmp, ec);
  Unregister(impl_->slot);
  impl_->slot = -1;
  impl_->done = true;
}

void OutputFile::Prepare() {
  HT_CHECK(!impl_->done, "output ", impl_->target.string(),
           " committed or aborted twice");
  std::error_code ec;
  if (!fs::is_regular_file(impl_->tmp, ec)) {
    HT_THROW("cannot write ", impl_->target.string(),
             ": the writer produced no file");
  }
  if (!impl_->nested) SyncPath(impl_->tmp, false);
  // The target may have become a directory since the check.
  CheckOutputFile(impl_->target);
}

void OutputFile::Publish() {
  std::error_code ec;
  fs::rename(impl_->tmp, impl_->target, ec);
  if (ec) {
    HT_THROW("cannot write ", impl_->target.string(), ": rename failed (",
             ec.message(), ")");
  }
  Unregister(impl_->slot);
  impl_->slot = -1;
  impl_->done = true;
}

void OutputFile::Finish() {
  if (!impl_->nested) SyncPath(Parent(impl_->target), true);
}

void OutputFile::Commit() {
  try {
    Prepare();
    Publish();
    Finish();
  } catch (...) {
    Abort();
    throw;
  }
}

// ---- OutputDirectory --------------------------------------------------------

struct OutputDirectory::Impl {
  fs::path target, tmp;
  fs::path old;  // the folder Publish replaced, until Finish removes it
  bool overwrite = false;
  int slot = -1;
  bool done = false;
};

OutputDirectory::OutputDirectory(const fs::path& target, bool overwrite)
    : impl_(new Impl) {
  CheckOutputDirectory(target, overwrite);
  impl_->target = target;
  impl_->overwrite = overwrite;
  const fs::path parent = Parent(target);
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    HT_THROW("cannot write ", target.string(), ": cannot create ",
             parent.string(), " (", ec.message(), ")");
  }
  if (!InsideTemporaryDirectory(target)) RemoveStaleTemporariesOnce(parent);
  impl_->tmp = parent / TemporaryName(target, true);
  impl_->slot = Register(impl_->tmp, true);
  fs::create_directory(impl_->tmp, ec);
  if (ec) {
    Abort();
    HT_THROW("cannot write ", target.string(), ": cannot create ",
             impl_->tmp.string(), " (", ec.message(), ")");
  }
}

OutputDirectory::~OutputDirectory() {
  if (impl_) Abort();
}

const fs::path& OutputDirectory::target() const { return impl_->target; }
const fs::path& OutputDirectory::temporary() const { return impl_->tmp; }

void OutputDirectory::Abort() {
  if (impl_->done) return;
  std::error_code ec;
  fs::remove_all(impl_->tmp, ec);
  Unregister(impl_->slot);
  impl_->slot = -1;
  impl_->done = true;
}

void OutputDirectory::Prepare() {
  HT_CHECK(!impl_->done, "output ", impl_->target.string(),
           " committed or aborted twice");
  WriteManifest(impl_->tmp);
  SyncTree(impl_->tmp);
  // Check again: the folder may have appeared or changed meanwhile.
  CheckOutputDirectory(impl_->target, impl_->overwrite);
}

void OutputDirectory::Publish() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(impl_->target, ec)) {
    old = Parent(impl_->target) / StrCat(".", impl_->target.filename().string(),
                                         ".old", getpid(), "@", Host(), "_0");
    fs::rename(impl_->target, old, ec);
    if (ec) {
      HT_THROW("cannot replace ", impl_->target.string(), ": ", ec.message());
    }
  }
  fs::rename(impl_->tmp, impl_->target, ec);
  if (ec) {
    std::error_code back;
    if (!old.empty()) fs::rename(old, impl_->target, back);
    HT_THROW("cannot write ", impl_->target.string(), ": rename failed (",
             ec.message(), ")");
  }
  Unregister(impl_->slot);
  impl_->slot = -1;
  impl_->done = true;
  impl_->old = std::move(old);
}

void OutputDirectory::Finish() {
  std::error_code ec;
  if (!impl_->old.empty()) fs::remove_all(impl_->old, ec);
  impl_->old.clear();
  SyncPath(Parent(impl_->target), true);
}

void OutputDirectory::Commit() {
  try {
    Prepare();
    Publish();
    Finish();
  } catch (...) {
    Abort();
    throw;
  }
}

// ---- StagedOutputs ----------------------------------------------------------

StagedOutputs::StagedOutputs(const fs::path& dir) : dir_(dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    HT_THROW("cannot write into ", dir.string(),
             ": it is a file, not a folder");
  }
  fs::path staging = dir.lexically_normal();
  if (staging.filename().empty()) staging = staging.parent_path();
  staging_ = std::make_unique<OutputDirectory>(
      Parent(staging) / (".staged_" + staging.filename().string()), false);
}

StagedOutputs::~StagedOutputs() = default;

fs::path StagedOutputs::Stage(const std::string& name) {
  CheckOutputFile(dir_ / name);
  names_.push_back(name);
  return staging_->temporary() / name;
}

void StagedOutputs::Commit() {
  const fs::path& tmp = staging_->temporary();
  for (const auto& name : names_) {
    std::error_code ec;
    if (!fs::is_regular_file(tmp / name, ec)) {
      HT_THROW("cannot write ", (dir_ / name).string(),
               ": the writer produced no file");
    }
  }
  SyncTree(tmp);
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    HT_THROW("cannot create ", dir_.string(), ": ", ec.message());
  }
  for (const auto& name : names_) {
    CheckOutputFile(dir_ / name);
    fs::rename(tmp / name, dir_ / name, ec);
    if (ec) {
      HT_THROW("cannot write ", (dir_ / name).string(), ": rename failed (",
               ec.message(), ")");
    }
  }
  SyncPath(dir_, true);
  staging_->Abort();  // removes the now empty staging folder
}

// ---- OutputSet --------------------------------------------------------------

OutputFile& OutputSet::AddFile(const fs::path& target) {
  for (const auto& f : files_) {
    if (SameFile(f->target(), target)) {
      HT_THROW("two outputs of this run are ", target.string());
    }
  }
  files_.push_back(std::make_unique<OutputFile>(target));
  return *files_.back();
}

OutputDirectory& OutputSet::AddDirectory(const fs::path& target,
                                         bool overwrite) {
  dirs_.push_back(std::make_unique<OutputDirectory>(target, overwrite));
  return *dirs_.back();
}

void OutputSet::CommitAll() {
  // Sync and check everything first, so that a failure renames nothing
  // (the outputs' destructors remove the temporaries); then every rename,
  // back to back; then the folders' syncs.
  for (const auto& f : files_) f->Prepare();
  for (const auto& d : dirs_) d->Prepare();
  try {
    for (const auto& d : dirs_) d->Publish();
    for (const auto& f : files_) f->Publish();
  } catch (...) {
    // The folders replaced so far go, as a lone Commit's would.
    for (const auto& d : dirs_) {
      try {
        d->Finish();
      } catch (...) {
      }
    }
    throw;
  }
  for (const auto& d : dirs_) d->Finish();
  for (const auto& f : files_) f->Finish();
}

}  // namespace handtrack
