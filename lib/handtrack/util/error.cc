#include "handtrack/util/error.h"

namespace handtrack::internal {

void ThrowCheckFailure(const char* file, int line, const char* condition,
                       const std::string& message) {
  if (!message.empty()) throw Error(message);
  throw Error(
      StrCat("internal check failed: ", condition, " (", file, ":", line, ")"));
}

}  // namespace handtrack::internal
