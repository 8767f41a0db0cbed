// libFuzzer target: ReadFingerpaintManifest on a benchmark folder whose
// manifest.json is the input, then FingerpaintSequences of every subject it
// names (the folder holds adult_medium/global/{depth,labels}/000000.png, so
// frame checks get past the first frame of that sequence).
#include "fuzz/fuzz_util.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  static const bool frames_made = [] {
    for (const char* kind : {"depth", "labels"}) {
      fuzz::WriteScratch(std::string("fingerpaint/adult_medium/global/") +
                             kind + "/000000.png",
                         "");
    }
    return true;
  }();
  (void)frames_made;
  fuzz::WriteScratch("fingerpaint/manifest.json", fuzz::Bytes(data, size));
  fuzz::Run([&] {
    const FingerpaintManifest m =
        ReadFingerpaintManifest(fuzz::ScratchDir() / "fingerpaint");
    FingerpaintSequences(m, m.subjects, m.frames_per_sequence);
  });
  return 0;
}
