#include "sequence_input.h"

#include <filesystem>

#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"

namespace handtrack {
namespace bench {

namespace fs = std::filesystem;

std::shared_ptr<const ReinitModel> LoadReinitModel(const std::string& path) {
  const fs::path model_path =
      path.empty() ? DataDir() / "models/reinit/default.h5" : fs::path(path);
  return std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
}

GeneratorInputs SequenceInputs(const std::string& camera,
                               const std::string& noise,
                               const std::string& hand,
                               const ReinitModel& model) {
  GeneratorInputs in;
  const fs::path camera_path =
      ResolveConfig(camera, "configs/cameras", "camera");
  in.camera = LoadCamera(camera_path);
  in.noise = ResolveSensorNoise(camera_path, noise);
  in.limits = DefaultJointLimits();
  in.proto_poses = DefaultProtoPoses();
  in.model = LoadHandModel(ResolveHandMesh(hand));
  in.model.limits = in.limits;
  in.render.backend = RenderBackend::kCpu;
  in.render.background_depth = model.background_depth();
  return in;
}

}  // namespace bench
}  // namespace handtrack
