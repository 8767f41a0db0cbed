// libFuzzer target: FrameSource::Open and Read of every frame of an HDF5 frame
// file.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/frame_source.h"
#include "handtrack/util/hdf5_check.h"

// The HDF5 check's child (util/hdf5_check.h) gets 4 s, within libFuzzer's
// -timeout=10 for the whole input.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  handtrack::SetHdf5CheckTimeout(4);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("frames.h5", fuzz::Bytes(data, size));
  fuzz::Run([&] {
    const FrameSource source = FrameSource::Open(path, 10.0f);
    for (long i = 0; i < source.size(); ++i) source.Read(i);
  });
  return 0;
}
