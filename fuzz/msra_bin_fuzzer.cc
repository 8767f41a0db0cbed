// libFuzzer target: an MSRA15 depth frame (.bin: 6 uint32 and a box of
// float mm) read by DatasetReader.
#include "fuzz/fuzz_util.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/datasets/public_dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  static const CameraIntrinsics camera = [] {
    CameraIntrinsics c;
    c.name = "msra";
    c.width = 320;
    c.height = 240;
    c.fx = c.fy = 241.42;
    c.cx = 160;
    c.cy = 120;
    return c;
  }();
  const auto path =
      fuzz::WriteScratch("msra/000000_depth.bin", fuzz::Bytes(data, size));
  fuzz::Run([&] {
    DatasetReader::Open(DatasetLayout::kMsra, path.parent_path(), camera)
        .Read(0);
  });
  return 0;
}
