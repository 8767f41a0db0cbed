// The Python module handtrack._handtrack (pybind11; docs/embedding.md):
// Camera, HandModel (with render_depth), Tracker and TrackResult, numpy
// arrays in and out, handtrack::Error as handtrack.Error.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>

#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/options_json.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/version.h"

namespace py = pybind11;
using namespace handtrack;

namespace {

using DepthArray = py::array_t<float, py::array::c_style>;

// A (H, W) float32 array of metres as a DepthImage (one copy: the tracker's
// images own their memory). Throws ValueError / TypeError on anything else.
DepthImage ToDepth(const py::array& frame, const CameraIntrinsics& camera) {
  if (frame.dtype().kind() != 'f' || frame.itemsize() != 4) {
    throw py::type_error("depth must be a float32 array of metres, got dtype " +
                         std::string(py::str(frame.dtype())));
  }
  if (frame.ndim() != 2) {
    throw py::value_error("depth must be 2-D (height, width), got " +
                          std::to_string(frame.ndim()) + " dimensions");
  }
  const auto a = DepthArray::ensure(frame);  // C order (no copy if it is)
  DepthImage depth(int(a.shape(1)), int(a.shape(0)));
  std::copy(a.data(), a.data() + a.size(), depth.data());
  (void)camera;
  return depth;
}

py::array_t<double> ToArray(const Eigen::Matrix3Xd& points) {
  py::array_t<double> out({py::ssize_t(points.cols()), py::ssize_t(3)});
  auto v = out.mutable_unchecked<2>();
  for (long j = 0; j < points.cols(); ++j) {
    for (int a = 0; a < 3; ++a) v(j, a) = points(a, j);
  }
  return out;
}

py::array_t<double> ToArray(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

struct PyHandModel {
  std::string path;
  HandModel model;
};

// The Python Tracker: its own model, hand and camera; one per thread.
class PyTracker {
 public:
  PyTracker(const std::string& model, const std::string& hand,
            const std::string& camera, const py::kwargs& options) {
    const std::filesystem::path model_path =
        model.empty() ? DataDir() / "models/reinit/default.h5"
                      : std::filesystem::path(model);
    model_ = std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
    hand_ = LoadHandModel(ResolveHandMesh(hand));
    camera_ = ResolveCamera(camera);
    TrackerOptions o;
    o.roi.size = model_->roi_size();
    o.render.backend = RenderBackend::kCpu;
    for (const auto& [key, value] : options) {
      const std::string k = py::str(key);
      if (k == "particles") {
        o.fitter.pso.particles = value.cast<int>();
      } else if (k == "generations") {
        o.fitter.pso.generations = value.cast<int>();
      } else if (k == "seed") {
        o.seed = value.cast<uint64_t>();
      } else if (k == "threads") {
        o.render.num_threads = value.cast<int>();
      } else if (k == "backend") {
        o.render.backend = ParseRenderBackend(value.cast<std::string>());
      } else if (k == "config") {
        // Tracker options from a run's configuration (its "tracker") or a
        // JSON file of options, as handtrack-track --config reads them.
        const std::string source = value.cast<std::string>();
        const OptionsJson j = ReadJsonFile(source);
        if (j.is_object() && j.contains("tracker")) {
          FromJson(j.at("tracker"), &o, source, "tracker");
        } else {
          FromJson(j, &o, source);
        }
        o.roi.size = model_->roi_size();
      } else {
        throw py::type_error("Tracker: unknown option '" + k +
                             "' (particles, generations, seed, threads, "
                             "backend, config)");
      }
    }
    const std::string problem = o.Validate();
    if (!problem.empty()) throw Error(problem);
    tracker_ = std::make_unique<Tracker>(model_, hand_, camera_, o);
  }

  TrackResult Track(const py::array& frame) {
    DepthImage depth = ToDepth(frame, camera_);
    py::gil_scoped_release release;
    return tracker_->Track(depth);
  }

  const CameraIntrinsics& camera() const { return camera_; }

 private:
  std::shared_ptr<const ReinitModel> model_;
  HandModel hand_;
  CameraIntrinsics camera_;
  std::unique_ptr<Tracker> tracker_;
};

}  // namespace

PYBIND11_MODULE(_handtrack, m) {
  m.doc() = "handtrack's tracking runtime (docs/embedding.md)";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  m.def("version", [] { return std::string(Version()); });
  m.def(
      "read_depth",
      [](const std::string& path, float background) {
        const DepthImage d = ReadDepthImage(path, background);
        DepthArray out({py::ssize_t(d.height()), py::ssize_t(d.width())});
        std::copy(d.data(), d.data() + d.size(), out.mutable_data());
        return out;
      },
      py::arg("path"), py::arg("background") = 10.0f,
      "A depth image (16-bit PNG in mm, or EXR in metres) as float32 metres; "
      "invalid pixels of a PNG become `background`");
  m.def(
      "data_dir", [] { return DataDir().string(); },
      "The installed (or source) data folder: models, configs, proto-poses");

  py::class_<CameraIntrinsics>(m, "Camera")
      .def(
          py::init([](const std::string& name) { return ResolveCamera(name); }),
          py::arg("name") = "kinect_v2",
          "A camera by name (configs/cameras/) or YAML path")
      .def_readonly("name", &CameraIntrinsics::name)
      .def_readonly("width", &CameraIntrinsics::width)
      .def_readonly("height", &CameraIntrinsics::height)
      .def_readonly("fx", &CameraIntrinsics::fx)
      .def_readonly("fy", &CameraIntrinsics::fy)
      .def_readonly("cx", &CameraIntrinsics::cx)
      .def_readonly("cy", &CameraIntrinsics::cy)
      .def("__repr__", [](const CameraIntrinsics& c) {
        return StrCat("Camera('", c.name, "', ", c.width, "x", c.height, ")");
      });

  py::class_<PyHandModel>(m, "HandModel")
      .def(py::init([](const std::string& name) {
             PyHandModel h;
             h.path = ResolveHandMesh(name).string();
             h.model = LoadHandModel(h.path);
             return h;
           }),
           py::arg("name") = "adult_medium",
           "A hand mesh by name (models/hands/), .glb or calibrated .yaml")
      .def_readonly("path", &PyHandModel::path)
      .def_property_readonly(
          "pose_size",
          [](const PyHandModel& h) { return h.model.layout().Size(); })
      .def("rest_pose",
           [](const PyHandModel& h) {
             return ToArray(h.model.layout().RestPose());
           })
      .def(
          "render_depth",
          [](const PyHandModel& h, const py::array_t<double>& pose,
             const CameraIntrinsics& camera, float background) {
            if (pose.ndim() != 1 || pose.shape(0) != h.model.layout().Size()) {
              throw py::value_error(StrCat("pose must have ",
                                           h.model.layout().Size(), " values"));
            }
            Eigen::VectorXd p(pose.shape(0));
            std::copy(pose.data(), pose.data() + pose.shape(0), p.data());
            RendererOptions options;
            options.backend = RenderBackend::kCpu;
            options.background_depth = background;
            std::vector<DepthImage> depths;
            {
              py::gil_scoped_release release;
              auto renderer = CreateDepthRenderer(options);
              renderer->SetMesh(h.model.mesh);
              PoseBatch batch;
              batch.Append(SkinningMatrices(
                  h.model.skeleton,
                  ForwardKinematics(h.model.skeleton, h.model.layout(), p)));
              renderer->Render(RenderView::FullImage(camera), batch, &depths,
                               nullptr);
            }
            DepthArray out(
                {py::ssize_t(camera.height), py::ssize_t(camera.width)});
            std::copy(depths[0].data(), depths[0].data() + depths[0].size(),
                      out.mutable_data());
            return out;
          },
          py::arg("pose"), py::arg("camera"), py::arg("background") = 10.0f,
          "The hand's depth (float32 metres, background elsewhere) in pose");

  py::class_<TrackResult>(m, "TrackResult")
      .def_readonly("hand_found", &TrackResult::hand_found)
      .def_readonly("lost", &TrackResult::lost)
      .def_readonly("reason", &TrackResult::reason)
      .def_readonly("energy", &TrackResult::energy)
      .def_readonly("confidence", &TrackResult::confidence)
      .def_property_readonly(
          "pose", [](const TrackResult& r) { return ToArray(r.pose); })
      .def_property_readonly(
          "joints", [](const TrackResult& r) { return ToArray(r.joints); })
      .def_property_readonly("timings_ms", [](const TrackResult& r) {
        py::dict d;
        d["roi"] = r.timings.roi_ms;
        d["reinit"] = r.timings.reinit_ms;
        d["fit"] = r.timings.fit_ms;
        d["total"] = r.timings.total_ms;
        return d;
      });

  py::class_<PyTracker>(m, "Tracker")
      .def(py::init<const std::string&, const std::string&, const std::string&,
                    const py::kwargs&>(),
           py::arg("model") = "", py::arg("hand") = "adult_medium",
           py::arg("camera") = "kinect_v2",
           "A tracker with the shipped (or given) model, a hand and a camera; "
           "options: particles, generations, seed, threads, backend, config")
      .def("track", &PyTracker::Track, py::arg("depth"),
           "Track one (H, W) float32 frame of metres; the GIL is released "
           "while it runs")
      .def_property_readonly("camera", &PyTracker::camera);
}
