#include "handtrack/io/data_path.h"

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {
namespace fs = std::filesystem;

fs::path DataDir() {
  if (const char* env = std::getenv("HANDTRACK_DATA_DIR"); env && *env) {
    return env;
  }
  return HANDTRACK_SOURCE_DIR;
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
