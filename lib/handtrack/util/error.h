#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace handtrack {

// The one exception type of the library. Messages name the file, the field
// and the expected value where there is one; tools print them as
// "error: <what>" and exit non-zero.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* file, int line,
                                    const char* condition,
                                    const std::string& message);
}  // namespace internal

// Builds a message from stream operands: StrCat("a", 1, 'b').
template <typename... Args>
std::string StrCat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}

}  // namespace handtrack

// Throws handtrack::Error when `condition` is false. The message operands are
// streamed, e.g. HT_CHECK(n > 0, "file ", path, ": expected n > 0, got ", n).
#define HT_CHECK(condition, ...)                               \
  do {                                                         \
    if (!(condition)) {                                        \
      ::handtrack::internal::ThrowCheckFailure(                \
          __FILE__, __LINE__, #condition,                      \
          ::handtrack::StrCat("" __VA_OPT__(, ) __VA_ARGS__)); \
    }                                                          \
  } while (false)

// Throws handtrack::Error with the streamed message (input errors: the
// message is for the user, so no source location is added).
#define HT_THROW(...) throw ::handtrack::Error(::handtrack::StrCat(__VA_ARGS__))
