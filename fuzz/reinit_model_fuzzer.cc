// libFuzzer target: ReinitModel::Load on an HDF5 model bundle.
#include "fuzz/fuzz_util.h"
#include "handtrack/reinit/reinit_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("model.h5", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReinitModel::Load(path); });
  return 0;
}
