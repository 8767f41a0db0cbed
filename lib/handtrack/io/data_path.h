#pragma once

#include <filesystem>
#include <string>

namespace handtrack {

// The directory holding configs/, protoposes/ and models/: $HANDTRACK_DATA_DIR
// if set; else, for an installed copy (a tool, the runtime library or the
// Python module under an install prefix), <prefix>/share/handtrack; else
// the source tree this build came from.
std::filesystem::path DataDir();

// Resolves a config argument: an existing file path is returned as is; a
// bare name (no '/' or extension) becomes DataDir()/<subdir>/<name>.yaml.
// Throws "unknown <what> '<name>'" listing the choices when neither exists.
std::filesystem::path ResolveConfig(const std::string& name_or_path,
                                    const std::string& subdir,
                                    const std::string& what);

// Resolves a hand mesh argument: an existing file is returned as is; a bare
// name becomes DataDir()/models/hands/<name>.glb. Throws "hand mesh not
// found: ..." otherwise.
std::filesystem::path ResolveHandMesh(const std::string& name_or_path);

}  // namespace handtrack
