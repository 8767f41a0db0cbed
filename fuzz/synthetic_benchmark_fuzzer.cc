// libFuzzer target: ReadSyntheticBenchmark on a benchmark folder. The input
// is manifest.json, then a line "%%", then ground_truth.jsonl; the folder
// also holds frames/000000.png to frames/000003.png (empty files: the reader
// only checks that frame files exist).
#include <string_view>

#include "fuzz/fuzz_util.h"
#include "handtrack/dataset/synthetic_benchmark.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  static const bool frames_made = [] {
    for (int i = 0; i < 4; ++i)
      fuzz::WriteScratch("synthetic/frames/00000" + std::to_string(i) + ".png",
                         "");
    return true;
  }();
  (void)frames_made;
  const std::string_view input = fuzz::Bytes(data, size);
  constexpr std::string_view kSeparator = "\n%%\n";
  const size_t split = input.find(kSeparator);
  const std::string_view manifest = input.substr(0, split);
  const std::string_view truth = split == std::string_view::npos
                                     ? std::string_view()
                                     : input.substr(split + kSeparator.size());
  fuzz::WriteScratch("synthetic/manifest.json", manifest);
  fuzz::WriteScratch("synthetic/ground_truth.jsonl", truth);
  fuzz::Run([&] { ReadSyntheticBenchmark(fuzz::ScratchDir() / "synthetic"); });
  return 0;
}
