// libFuzzer target: ReadDepthImage / ReadDepthPng16 and ReadLabelPng on a .png
// file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/depth_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("input.png", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReadDepthImage(path, 10.0f); });
  fuzz::Run([&] { ReadLabelPng(path); });
  return 0;
}
