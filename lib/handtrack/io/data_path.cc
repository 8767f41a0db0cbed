#include "handtrack/io/data_path.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {
namespace fs = std::filesystem;

namespace {

// <prefix>/share/handtrack when the code runs from an installed copy: the
// file holding this function (a tool in <prefix>/bin, the runtime library
// in <prefix>/lib, the Python module deeper under lib/) has an ancestor
// with share/handtrack/configs. Empty otherwise (the build tree).
fs::path InstalledDataDir() {
  std::vector<fs::path> objects;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&InstalledDataDir), &info) &&
      info.dli_fname && *info.dli_fname) {
    objects.push_back(info.dli_fname);
  }
  objects.push_back("/proc/self/exe");
  for (const fs::path& object : objects) {
    std::error_code ec;
    fs::path dir = fs::canonical(object, ec).parent_path();
    if (ec) continue;
    for (int up = 0; up < 5 && !dir.empty(); ++up) {
      const fs::path share = dir / "share" / "handtrack";
      if (fs::is_directory(share / "configs" / "cameras", ec)) return share;
      if (dir == dir.root_path()) break;
      dir = dir.parent_path();
    }
  }
  return {};
}

}  // namespace

fs::path DataDir() {
  if (const char* env = std::getenv("HANDTRACK_DATA_DIR"); env && *env) {
    return env;
  }
  static const fs::path installed = InstalledDataDir();
  return installed.empty() ? fs::path(HANDTRACK_SOURCE_DIR) : installed;
}

fs::path ResolveConfig(const std::string& name_or_path,
                       const std::string& subdir, const std::string& what) {
  if (fs::is_regular_file(name_or_path)) return name_or_path;
  const bool bare = name_or_path.find('/') == std::string::npos &&
                    fs::path(name_or_path).extension().empty();
  if (bare) {
    const fs::path candidate = DataDir() / subdir / (name_or_path + ".yaml");
    if (fs::is_regular_file(candidate)) return candidate;
  }
  std::vector<std::string> choices;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(DataDir() / subdir, ec)) {
    if (entry.path().extension() == ".yaml") {
      choices.push_back(entry.path().stem().string());
    }
  }
  std::sort(choices.begin(), choices.end());
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  if (!bare && fs::is_directory(name_or_path)) {
    HT_THROW(what, " file ", name_or_path, " is a directory, not a file");
  }
  if (!bare) HT_THROW(what, " file not found: ", name_or_path);
  HT_THROW("unknown ", what, " '", name_or_path, "' (known: ", list,
           "; or give a path to a .yaml file)");
}

fs::path ResolveHandMesh(const std::string& name_or_path) {
  if (fs::is_regular_file(name_or_path)) return name_or_path;
  if (fs::is_directory(name_or_path)) {
    HT_THROW("hand mesh ", name_or_path, " is a directory, not a file");
  }
  const bool bare = name_or_path.find('/') == std::string::npos &&
                    fs::path(name_or_path).extension().empty();
  if (bare) {
    const fs::path p = DataDir() / "models" / "hands" / (name_or_path + ".glb");
    if (fs::is_regular_file(p)) return p;
    HT_THROW("hand mesh not found: ", p.string(),
             " (build it with handtrack-mesh --shape ", name_or_path, ")");
  }
  HT_THROW("hand mesh not found: ", name_or_path);
}

}  // namespace handtrack
