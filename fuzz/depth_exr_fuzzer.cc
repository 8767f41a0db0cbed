// libFuzzer target: ReadDepthImage / ReadDepthExr on an .exr file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/depth_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("input.exr", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReadDepthImage(path, 10.0f); });
  return 0;
}
