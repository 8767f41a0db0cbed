#include "handtrack/util/version.h"

namespace handtrack {

const char* Version() { return HANDTRACK_VERSION; }

}  // namespace handtrack
