#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/geometry/box.h"
#include "handtrack/geometry/camera.h"
#include "handtrack/hand/hand_mesh.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/image/image.h"

namespace handtrack {

// What to render: the region `box` (pixel-edge coordinates) of the full
// camera image, resampled to width x height pixels. For the paper's RoI
// tiles box is the RoI bounding box B and width = height = S; the
// projection is off-centre and perspective-correct wherever B lies. For a
// full image, use FullImage().
struct RenderView {
  CameraIntrinsics camera;
  Box2d box;
  int width = 64;
  int height = 64;

  static RenderView FullImage(const CameraIntrinsics& camera) {
    return {camera, camera.ImageBox(), camera.width, camera.height};
  }
  // Intrinsics of the output image (see CameraIntrinsics::Crop).
  CameraIntrinsics OutputCamera() const {
    return camera.Crop(box, width, height);
  }
  std::string Validate() const;
};

// Skinning inputs for N poses: matrices[p * num_joints + j] is joint j's
// SkinMatrix for pose p (from SkinningMatrices()).
struct PoseBatch {
  int num_poses = 0;
  int num_joints = 0;
  std::vector<SkinMatrix> matrices;

  void Append(const std::vector<SkinMatrix>& pose_matrices);
  const SkinMatrix* Pose(int p) const {
    return matrices.data() + size_t(p) * num_joints;
  }
};

// Which DepthRenderer CreateDepthRenderer makes.
enum class RenderBackend {
  kAuto,  // egl when the EGL device is a hardware GPU, else cpu
  kCpu,   // the reference tile rasterizer
  kEgl,   // OpenGL 4.5 through a headless EGL context
};

// "auto", "cpu" or "egl" (the names of the tools' --backend); throws
// handtrack::Error naming the bad value and the accepted ones. Accepts "egl"
// in every build: whether that backend exists is CreateDepthRenderer's to say.
RenderBackend ParseRenderBackend(const std::string& name);
// The name ParseRenderBackend accepts for `backend`.
std::string RenderBackendName(RenderBackend backend);

struct RendererOptions {
  RenderBackend backend = RenderBackend::kAuto;
  float background_depth = kDefaultBackgroundDepth;  // z_bg, metres
  float truncation = 0.1f;  // tau of the golden energy, metres
  bool cull_back_faces = true;
  int num_threads = 0;  // cpu backend threads; 0 = all cores

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("backend", self.backend, RenderBackendName, ParseRenderBackend);
    v("background_depth", self.background_depth);
    v("truncation", self.truncation);
    v("cull_back_faces", self.cull_back_faces);
    v("num_threads", self.num_threads);
  }
};

// Renders posed hand meshes into depth (and part-label) images and scores
// them with the golden energy. Depth is camera-frame z in metres; pixels the
// mesh does not cover, and fragments outside [camera.min_depth,
// camera.max_depth], hold options.background_depth. Coverage is sampled at
// pixel centres. Labels are per triangle (HandMesh::triangle_labels), 0
// where empty. Backends agree to within rasterization round-off.
class DepthRenderer {
 public:
  virtual ~DepthRenderer() = default;
  virtual std::string Name() const = 0;
  const RendererOptions& options() const { return options_; }

  // Must be called before rendering; may be called again to switch meshes.
  virtual void SetMesh(const HandMesh& mesh) = 0;

  // Renders every pose of `batch`. `depths` is resized to batch.num_poses
  // images of view.width x view.height; `labels` likewise when non-null.
  virtual void Render(const RenderView& view, const PoseBatch& batch,
                      std::vector<DepthImage>* depths,
                      std::vector<LabelImage>* labels) = 0;

  // Golden energies E = sum_ij min(|z_ij - r_ij|, tau) of every pose of
  // `batch` against `observed` (view-sized; invalid pixels already z_bg).
  virtual void Energies(const RenderView& view, const PoseBatch& batch,
                        const DepthImage& observed,
                        std::vector<float>* energies) = 0;

  // Writes pose p's num_joints skinning matrices to out; called
  // concurrently for different poses.
  using PoseMatrices = std::function<void(int p, SkinMatrix* out)>;
  // Energies of num_poses poses whose matrices `matrices` makes on demand,
  // the same as Energies of the batch they make. The CPU backend makes
  // each pose's matrices on the thread that renders it (one parallel loop
  // instead of two); the default makes the batch in parallel, then calls
  // Energies.
  virtual void EnergiesOf(const RenderView& view, int num_poses, int num_joints,
                          const PoseMatrices& matrices,
                          const DepthImage& observed,
                          std::vector<float>* energies);

 protected:
  explicit DepthRenderer(const RendererOptions& options) : options_(options) {}
  RendererOptions options_;

 private:
  PoseBatch batch_;  // EnergiesOf's, reused
};

// Creates the backend options.backend names; throws with the reason if it
// cannot be created (e.g. no EGL display for kEgl, or kEgl in a build
// configured with -DHANDTRACK_WITH_EGL=OFF). kAuto is cpu in such a build.
std::unique_ptr<DepthRenderer> CreateDepthRenderer(
    const RendererOptions& options);

// Names of the backends compiled into this build: "cpu" always, then "egl"
// unless configured with -DHANDTRACK_WITH_EGL=OFF.
std::vector<std::string> AvailableRenderBackends();

// The golden energy of one rendered image against the observed one (CPU
// reference; sizes must match).
double GoldenEnergy(const DepthImage& observed, const DepthImage& rendered,
                    float truncation);

}  // namespace handtrack
