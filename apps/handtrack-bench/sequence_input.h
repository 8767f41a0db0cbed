#pragma once
// The generated FINGERPAINT-style sequences handtrack-bench track and speed
// evaluate on.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/reinit/reinit_model.h"

namespace handtrack {
namespace bench {

// The reinitializer bundle at `path`, or models/reinit/default.h5 when
// `path` is empty.
std::shared_ptr<const ReinitModel> LoadReinitModel(const std::string& path);

// Generator inputs for camera `camera` (a name or YAML path) with noise
// `noise` ("camera" or "none") and hand mesh `hand` (a .glb path or a name
// in models/hands/); the renderer draws on the CPU with `model`'s
// background depth.
GeneratorInputs SequenceInputs(const std::string& camera,
                               const std::string& noise,
                               const std::string& hand,
                               const ReinitModel& model);

}  // namespace bench
}  // namespace handtrack
