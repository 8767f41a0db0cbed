// libFuzzer target: LoadPoses on a pose JSON file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/pose_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("poses.json", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadPoses(path); });
  return 0;
}
