// libFuzzer target: ReadMatFile on a MATLAB MAT-file (NYU's joint_data.mat).
#include "fuzz/fuzz_util.h"
#include "handtrack/io/mat_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("joint_data.mat", fuzz::Bytes(data, size));
  fuzz::Run([&] { ReadMatFile(path); });
  return 0;
}
