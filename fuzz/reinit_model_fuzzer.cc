// libFuzzer target: ReinitModel::Load on an HDF5 model bundle.
#include "fuzz/fuzz_util.h"
#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/util/hdf5_check.h"

// The HDF5 check's child (util/hdf5_check.h) gets 4 s, within libFuzzer's
// -timeout=10 for the whole input.
//
// ReinitModel's default bins (RotationBins::Default(), a static computed
// once per process: 20 Lloyd iterations over 20000 samples) take seconds
// under ASan; computed here, they do not count against the first input's
// time limit.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  handtrack::RotationBins::Default();
  handtrack::SetHdf5CheckTimeout(4);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("model.h5", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReinitModel::Load(path); });
  return 0;
}
