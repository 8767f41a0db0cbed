// libFuzzer target: TrainingSetReader and Read of all samples, a few at a time.
#include <algorithm>

#include "fuzz/fuzz_util.h"
#include "handtrack/dataset/training_set.h"
#include "handtrack/util/hdf5_check.h"

// The HDF5 check's child (util/hdf5_check.h) gets 4 s, within libFuzzer's
// -timeout=10 for the whole input.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  handtrack::SetHdf5CheckTimeout(4);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("train.h5", fuzz::Bytes(data, size));
  fuzz::Run([&] {
    const TrainingSetReader reader(path);
    constexpr long kBatch = 8;
    for (long i = 0; i < reader.info().count; i += kBatch)
      reader.Read(i, std::min(kBatch, reader.info().count - i));
  });
  return 0;
}
