#include "common/app_main.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "handtrack/util/error.h"
#include "handtrack/util/output.h"

namespace handtrack {

int RunTool(const std::string& tool, const std::function<void()>& body) {
  SetOutputToolName(tool);
  try {
    body();
    return 0;
  } catch (const cxxopts::exceptions::exception& e) {
    std::fprintf(stderr, "error: %s (see %s --help)\n", e.what(), tool.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  }
  // Every output's temporary is gone (their destructors ran while the error
  // unwound). Exit without the libraries' exit handlers: after a failed
  // write HDF5's own clean-up at exit crashes on the file it could not close
  // (HDF5 1.10, H5F__close_cb), turning a clean error into a segfault.
  std::cout.flush();
  std::fflush(nullptr);
  std::_Exit(1);
}

void AddSceneFlags(cxxopts::Options& cli, bool hand) {
  cli.add_options()("c,camera", "Camera (name or YAML path)",
                    cxxopts::value<std::string>()->default_value("kinect_v2"))(
      "noise", "camera (the camera's noise model) or none",
      cxxopts::value<std::string>()->default_value("camera"));
  if (!hand) return;
  cli.add_options()(
      "hand", "Hand mesh: a .glb path or a name in models/hands/",
      cxxopts::value<std::string>()->default_value("adult_medium"));
}

void RequireFlags(const cxxopts::ParseResult& args,
                  std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (!args.count(name)) HT_THROW("--", name, " is required");
  }
}

bool ParseOrHelp(cxxopts::Options& options, int argc, char** argv,
                 cxxopts::ParseResult* result,
                 std::initializer_list<const char*> required) {
  options.add_options("help")("h,help", "Print this help");
  *result = options.parse(argc, argv);
  if (result->count("help")) {
    std::cout << options.help() << std::endl;
    return false;
  }
  if (!result->unmatched().empty()) {
    HT_THROW("unexpected argument '", result->unmatched().front(), "'");
  }
  RequireFlags(*result, required);
  return true;
}

}  // namespace handtrack
