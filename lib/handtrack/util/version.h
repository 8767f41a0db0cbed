#pragma once

namespace handtrack {

// The project version (CMake's PROJECT_VERSION), recorded in every output
// file's metadata.
const char* Version();

}  // namespace handtrack
