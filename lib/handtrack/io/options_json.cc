#include "handtrack/io/options_json.h"

#include <charconv>
#include <cstdlib>
#include <fstream>

namespace handtrack {

OptionsJson ReadJsonFile(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) {
    HT_THROW(path.string(), ": is a directory, expected a JSON file");
  }
  std::ifstream in(path);
  if (!in) HT_THROW(path.string(), ": cannot open");
  try {
    return OptionsJson::parse(in);
  } catch (const std::exception& e) {
    HT_THROW(path.string(), ": invalid JSON: ", e.what());
  }
}

double ShortestDouble(float value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  *result.ptr = '\0';
  return std::strtod(buffer, nullptr);
}

}  // namespace handtrack
