// libFuzzer target: LoadJointMap on a joint map YAML (configs/joints/).
#include "fuzz/fuzz_util.h"
#include "handtrack/io/datasets/joint_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("map.yaml", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadJointMap(path); });
  return 0;
}
