#pragma once

#include <cxxopts.hpp>
#include <functional>
#include <initializer_list>
#include <string>

namespace handtrack {

// Runs a tool's body: returns 0 when it returns; on any exception (library
// errors and bad options alike) prints "error: <message>" and ends the
// process with exit status 1 at once, skipping the libraries' exit handlers
// (see app_main.cc). Options errors also print a hint to --help.
int RunTool(const std::string& tool, const std::function<void()>& body);

// --camera (name or YAML path, default kinect_v2) and --noise (camera or
// none, default camera), and with `hand` --hand (default adult_medium): the
// scene of the tools that render data.
void AddSceneFlags(cxxopts::Options& cli, bool hand = true);

// Throws "--NAME is required" for the first of `names` not given.
void RequireFlags(const cxxopts::ParseResult& args,
                  std::initializer_list<const char*> names);

// Parses argv; on --help prints the help text and returns false (exit 0).
// Then throws "--NAME is required" for the first of `required` not given.
bool ParseOrHelp(cxxopts::Options& options, int argc, char** argv,
                 cxxopts::ParseResult* result,
                 std::initializer_list<const char*> required = {});

}  // namespace handtrack
