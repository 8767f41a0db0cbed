// libFuzzer target: LoadCamera and LoadSensorNoise on a camera YAML file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/config_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("camera.yaml", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadCamera(path); });
  fuzz::Run([&] { LoadSensorNoise(path); });
  return 0;
}
