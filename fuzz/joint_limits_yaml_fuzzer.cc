// libFuzzer target: LoadJointLimits on a joint-limits YAML file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/config_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("limits.yaml", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadJointLimits(path); });
  return 0;
}
