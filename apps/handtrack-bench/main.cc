// handtrack-bench: measurements of the toolchain's parts on held-out data,
// one subcommand per benchmark (subcommands.h).
#include <cstdio>
#include <string>

#include "common/app_main.h"
#include "handtrack/util/error.h"
#include "subcommands.h"

namespace {

struct Subcommand {
  const char* name;
  const char* help;  // one line
  void (*run)(int argc, char** argv);
};

constexpr Subcommand kSubcommands[] = {
    {"reinit", "evaluate reinitializer models", handtrack::bench::Reinit},
    {"segmenter", "evaluate a model's hand/arm segmenter",
     handtrack::bench::Segmenter},
    {"track", "track a generated sequence against its ground truth",
     handtrack::bench::Track},
    {"synthetic", "the SYNTHETIC evaluation and its ablations",
     handtrack::bench::Synthetic},
    {"fingerpaint", "the FINGERPAINT evaluation",
     handtrack::bench::Fingerpaint},
    {"speed", "per-stage times per setting and backend",
     handtrack::bench::Speed},
    {"foreign", "track hands the tracker is not given (issue 15)",
     handtrack::bench::Foreign},
    {"dataset", "score a sequence of a public dataset's layout (issue 19)",
     handtrack::bench::Dataset},
};

// "reinit|segmenter|...".
std::string Names() {
  std::string names;
  for (const Subcommand& s : kSubcommands) {
    names += std::string(names.empty() ? "" : "|") + s.name;
  }
  return names;
}

}  // namespace

int main(int argc, char** argv) {
  return handtrack::RunTool("handtrack-bench", [&] {
    const std::string first = argc > 1 ? argv[1] : "";
    for (const Subcommand& s : kSubcommands) {
      if (first == s.name) return s.run(argc - 1, argv + 1);
    }
    if (first == "--help" || first == "-h") {
      std::printf("Usage: handtrack-bench %s [OPTION...]\n", Names().c_str());
      for (const Subcommand& s : kSubcommands) {
        std::printf("  %-12s %s (handtrack-bench %s --help)\n", s.name, s.help,
                    s.name);
      }
      return;
    }
    HT_THROW("unknown or missing benchmark; usage: handtrack-bench ", Names(),
             " --help");
  });
}
