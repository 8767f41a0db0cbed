// libFuzzer target: ReinitModel::Load on an HDF5 model bundle.
#include "fuzz/fuzz_util.h"
#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/reinit/reinit_model.h"

// ReinitModel's default bins (RotationBins::Default(), a static computed
// once per process: 20 Lloyd iterations over 20000 samples) take seconds
// under ASan; computed here, they do not count against the first input's
// time limit.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  handtrack::RotationBins::Default();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("model.h5", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReinitModel::Load(path); });
  return 0;
}
