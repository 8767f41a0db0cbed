// libFuzzer target: LoadHandMesh (ImportRiggedMesh with the identity rig map)
// on a .glb file.
#include "fuzz/fuzz_util.h"
#include "handtrack/hand/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace handtrack;
  const auto path = fuzz::WriteScratch("hand.glb", fuzz::Bytes(data, size));
  fuzz::Run([&] { LoadHandMesh(path); });
  return 0;
}
