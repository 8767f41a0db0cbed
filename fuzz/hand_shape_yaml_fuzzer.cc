// libFuzzer target: LoadHandShape on a hand-shape YAML file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/config_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("hand.yaml", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadHandShape(path); });
  return 0;
}
