// The driver half of the EGL backend: OpenGL 4.5 core, no loader library
// (the entry points come from libOpenGL through GL_GLEXT_PROTOTYPES).
//
// One batch of N poses renders into one atlas of cells of view.width x
// view.height pixels with a single instanced draw: instance p skins the
// mesh with pose p's matrices in the vertex shader (an SSBO of 3 x 4
// matrices), projects it with the view's cropped intrinsics, and maps its
// clip coordinates affinely into cell p, with four gl_ClipDistance planes at
// the cell's edges so nothing leaks into a neighbour. Window coordinates are
// image coordinates plus 0.5 with no y flip, so window pixel centres are the
// OpenCV pixel centres, framebuffer row 0 is image row 0, and front faces
// (negative signed area in y-down pixel coordinates) are GL_CW. The colour
// attachment receives camera z = 1 / gl_FragCoord.w (exactly the
// perspective-correct depth of the CPU reference); the 32-bit float depth
// buffer only resolves visibility. Labels come from an SSBO indexed by
// gl_PrimitiveID. Energies are reduced by a compute shader, one work group
// per cell, so only N floats come back. If N cells do not fit the GL size
// limits, the batch is split into as few draws as fit.
//
// Threading: a renderer is single-threaded. Calls must not overlap; each
// binds the renderer's context on the calling thread for its duration and
// then restores whatever was current there, so consecutive calls may come
// from different threads.
//
// Differences from the CPU reference (see backend_agreement_test.cc): both
// snap vertices to a 1/256-pixel grid and apply the top-left rule to pixel
// centres exactly on an edge, so coverage agrees except where GL's own float
// round-off moves a snapped vertex (a cell's position in the atlas changes
// it); a triangle with a vertex at or behind the camera plane is clipped at
// min_depth here but dropped whole by the CPU renderer.

#define GL_GLEXT_PROTOTYPES 1
#include "handtrack/render/gl/gl_renderer.h"

#include <GL/glcorearb.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "handtrack/render/gl/egl_context.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {

constexpr int kEnergyGroupSize = 256;
// Pixels one energy work group sums (before the limit on group counts).
constexpr int kEnergyPixelsPerGroup = 4096;
// Work group counts every GL 4.5 implementation supports per dimension.
constexpr int kMaxWorkGroups = 65535;

// Vertex attribute locations and buffer bindings shared by the shaders.
constexpr GLuint kPositionAttrib = 0;
constexpr GLuint kJointsAttrib = 1;
constexpr GLuint kWeightsAttrib = 2;
constexpr GLuint kSkinBinding = 0;
constexpr GLuint kLabelBinding = 1;
constexpr GLuint kSumBinding = 2;
constexpr GLuint kEnergyBinding = 3;

const char* kVertexShader = R"(
layout(location = 0) in vec3 rest_position;
layout(location = 1) in ivec4 joints;
layout(location = 2) in vec4 weights;

// Row-major 3 x 4 skin matrices of this draw's poses: three vec4 rows
// each, pose-major.
layout(std430, binding = 0) readonly buffer SkinMatrices { vec4 skin_rows[]; };

layout(location = 0) uniform int num_joints;
layout(location = 1) uniform int cells_per_row;
// Clip x = proj.x * X + proj.y * Z, clip y = proj.z * Y + proj.w * Z.
layout(location = 2) uniform vec4 proj;
// Clip z = proj_z.x * Z + proj_z.y (near -> -1, far -> +1).
layout(location = 3) uniform vec2 proj_z;
// Cell size over atlas size, x and y.
layout(location = 4) uniform vec2 cell_scale;

out float gl_ClipDistance[4];

void main() {
  int base = 3 * (gl_InstanceID * num_joints);
  vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0);
  for (int k = 0; k < 4; ++k) {
    int m = base + 3 * joints[k];
    r0 += weights[k] * skin_rows[m];
    r1 += weights[k] * skin_rows[m + 1];
    r2 += weights[k] * skin_rows[m + 2];
  }
  vec4 p = vec4(rest_position, 1.0);
  vec3 x = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
  vec4 cell_clip = vec4(proj.x * x.x + proj.y * x.z, proj.z * x.y + proj.w * x.z,
                        proj_z.x * x.z + proj_z.y, x.z);
  gl_ClipDistance[0] = cell_clip.w + cell_clip.x;
  gl_ClipDistance[1] = cell_clip.w - cell_clip.x;
  gl_ClipDistance[2] = cell_clip.w + cell_clip.y;
  gl_ClipDistance[3] = cell_clip.w - cell_clip.y;
  vec2 cell = vec2(gl_InstanceID % cells_per_row, gl_InstanceID / cells_per_row);
  vec2 offset = (2.0 * cell + 1.0) * cell_scale - 1.0;
  gl_Position = vec4(cell_clip.xy * cell_scale + cell_clip.w * offset,
                     cell_clip.zw);
}
)";

const char* kFragmentShader = R"(
layout(location = 0) out float depth;
#ifdef WITH_LABELS
layout(location = 1) out uint label;
layout(std430, binding = 1) readonly buffer TriangleLabels { uint labels[]; };
#endif

void main() {
  depth = 1.0 / gl_FragCoord.w;
#ifdef WITH_LABELS
  label = labels[gl_PrimitiveID];
#endif
}
)";

// Pass 1: work group (slice, cell) sums min(|observed - rendered|, tau)
// over its slice of the cell's pixels. With one slice per cell the sums are
// the energies; otherwise pass 2 adds each cell's slices.
const char* kEnergyShader = R"(
layout(local_size_x = GROUP_SIZE) in;
layout(binding = 0) uniform sampler2D rendered;
layout(binding = 1) uniform sampler2D observed;
layout(std430, binding = 2) writeonly buffer Sums { float sums[]; };

layout(location = 0) uniform ivec2 tile_size;
layout(location = 1) uniform int cells_per_row;
layout(location = 2) uniform int first_pose;
layout(location = 3) uniform float truncation;
layout(location = 4) uniform int slices;
layout(location = 5) uniform int pixels_per_slice;

shared float partial[GROUP_SIZE];

void main() {
  int slice = int(gl_WorkGroupID.x);
  int cell = int(gl_WorkGroupID.y);
  ivec2 origin = ivec2(cell % cells_per_row, cell / cells_per_row) * tile_size;
  int lid = int(gl_LocalInvocationID.x);
  int begin = slice * pixels_per_slice;
  int end = min(begin + pixels_per_slice, tile_size.x * tile_size.y);
  float sum = 0.0;
  for (int i = begin + lid; i < end; i += GROUP_SIZE) {
    ivec2 q = ivec2(i % tile_size.x, i / tile_size.x);
    float r = texelFetch(rendered, origin + q, 0).r;
    float o = texelFetch(observed, q, 0).r;
    sum += min(abs(o - r), truncation);
  }
  partial[lid] = sum;
  barrier();
  for (int s = GROUP_SIZE / 2; s > 0; s >>= 1) {
    if (lid < s) partial[lid] += partial[lid + s];
    barrier();
  }
  if (lid == 0) sums[(first_pose + cell) * slices + slice] = partial[0];
}
)";

// Pass 2: energies[p] = sum of pose p's slice sums.
const char* kEnergySumShader = R"(
layout(local_size_x = 64) in;
layout(std430, binding = 2) readonly buffer Sums { float sums[]; };
layout(std430, binding = 3) writeonly buffer Energies { float energies[]; };

layout(location = 0) uniform int num_poses;
layout(location = 1) uniform int slices;

void main() {
  int p = int(gl_GlobalInvocationID.x);
  if (p >= num_poses) return;
  float sum = 0.0;
  for (int s = 0; s < slices; ++s) sum += sums[p * slices + s];
  energies[p] = sum;
}
)";

std::string GlErrorName(GLenum error) {
  switch (error) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    case GL_STACK_OVERFLOW:
      return "GL_STACK_OVERFLOW";
    case GL_STACK_UNDERFLOW:
      return "GL_STACK_UNDERFLOW";
    default:
      return StrCat("GL error 0x", std::hex, error);
  }
}

// Throws with every pending GL error, naming the stage that raised it.
void CheckGl(const char* stage) {
  std::string errors;
  for (GLenum e = glGetError(); e != GL_NO_ERROR; e = glGetError()) {
    if (!errors.empty()) errors += ", ";
    errors += GlErrorName(e);
    if (errors.size() > 200) break;
  }
  if (!errors.empty()) HT_THROW("OpenGL: ", errors, " in ", stage);
}

std::string GlString(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

bool IsSoftwareRenderer(const std::string& renderer) {
  std::string lower = renderer;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "software"}) {
    if (lower.find(name) != std::string::npos) return true;
  }
  return false;
}

// Checks for a 4.5 core context; returns the problem or "".
std::string CheckGlVersion() {
  GLint major = 0, minor = 0, profile = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  if (glGetError() != GL_NO_ERROR || major * 10 + minor < 45 ||
      (profile & GL_CONTEXT_CORE_PROFILE_BIT) == 0) {
    return StrCat("need OpenGL 4.5 core, got \"", GlString(GL_VERSION), "\" (",
                  major, ".", minor, ", profile mask ", profile, ")");
  }
  return "";
}

GLuint CompileShader(GLenum type, const std::string& source, const char* name) {
  GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    HT_THROW("OpenGL: compiling the ", name, " shader failed: ", log.c_str());
  }
  return shader;
}

GLuint LinkProgram(const std::vector<GLuint>& shaders, const char* name) {
  GLuint program = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(program, s);
  glLinkProgram(program);
  for (GLuint s : shaders) {
    glDetachShader(program, s);
    glDeleteShader(s);
  }
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    HT_THROW("OpenGL: linking the ", name, " program failed: ", log.c_str());
  }
  return program;
}

std::string Header(const std::string& defines) {
  return "#version 450 core\n" + defines;
}

// How one batch maps onto atlas cells.
struct AtlasLayout {
  int cell_width = 0;
  int cell_height = 0;
  int cells_per_row = 0;
  int rows_per_draw = 0;   // rows of a full draw
  int cells_per_draw = 0;  // <= cells_per_row * rows_per_draw
};

class EglRenderer final : public DepthRenderer {
 public:
  // max_atlas_size > 0 caps the atlas side below GL's limits (tests use it
  // to exercise split batches).
  EglRenderer(const RendererOptions& options, int max_atlas_size);
  ~EglRenderer() override;

  std::string Name() const override { return "egl"; }
  void SetMesh(const HandMesh& mesh) override;
  void Render(const RenderView& view, const PoseBatch& batch,
              std::vector<DepthImage>* depths,
              std::vector<LabelImage>* labels) override;
  void Energies(const RenderView& view, const PoseBatch& batch,
                const DepthImage& observed,
                std::vector<float>* energies) override;

 private:
  void CheckInputs(const RenderView& view, const PoseBatch& batch) const;
  AtlasLayout Layout(const RenderView& view, int num_poses,
                     int num_joints) const;
  // Uploads the matrices of poses [first, first + count).
  void UploadSkinMatrices(const PoseBatch& batch, int first, int count);
  void EnsureAtlas(int width, int height);
  // (Re)creates *buffer with at least `bytes` of immutable storage.
  static void EnsureBuffer(GLsizeiptr bytes, GLbitfield flags, GLuint* buffer,
                           GLsizeiptr* capacity);
  // Clears the atlas and draws the `count` uploaded poses into cells
  // 0..count-1.
  void DrawCells(const RenderView& view, const AtlasLayout& layout,
                 int num_joints, int count, bool with_labels);
  void DeleteObjects();

  std::unique_ptr<EglContext> context_;
  int max_size_ = 0;         // largest framebuffer side GL allows here
  long max_skin_bytes_ = 0;  // GL_MAX_SHADER_STORAGE_BLOCK_SIZE

  GLuint depth_program_ = 0;
  GLuint label_program_ = 0;
  GLuint energy_program_ = 0;
  GLuint energy_sum_program_ = 0;

  GLuint vao_ = 0;
  GLuint position_buffer_ = 0;
  GLuint joint_buffer_ = 0;
  GLuint weight_buffer_ = 0;
  GLuint index_buffer_ = 0;
  GLuint label_buffer_ = 0;
  GLuint skin_buffer_ = 0;
  GLsizeiptr skin_capacity_ = 0;
  GLuint energy_buffer_ = 0;  // N floats
  GLsizeiptr energy_capacity_ = 0;
  GLuint sum_buffer_ = 0;  // N x slices partial sums (large views only)
  GLsizeiptr sum_capacity_ = 0;

  GLuint framebuffer_ = 0;
  GLuint depth_texture_ = 0;       // R32F camera z
  GLuint label_texture_ = 0;       // R8UI
  GLuint depth_renderbuffer_ = 0;  // D32F, visibility only
  int atlas_width_ = 0;
  int atlas_height_ = 0;

  GLuint observed_texture_ = 0;
  int observed_width_ = 0;
  int observed_height_ = 0;

  bool have_mesh_ = false;
  int num_triangles_ = 0;
  int min_num_joints_ = 0;  // 1 + the largest joint index the mesh uses

  std::vector<float> staging_;
  std::vector<uint8_t> label_staging_;
};

EglRenderer::EglRenderer(const RendererOptions& options, int max_atlas_size)
    : DepthRenderer(options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "renderer options: ", problem);
  context_ = EglContext::Create();
  EglContext::ScopedCurrent current(*context_);
  const std::string version_problem = CheckGlVersion();
  if (!version_problem.empty()) HT_THROW("EGL backend: ", version_problem);

  GLint texture_size = 0, renderbuffer_size = 0, fb_width = 0, fb_height = 0;
  GLint viewport[2] = {0, 0};
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &texture_size);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer_size);
  glGetIntegerv(GL_MAX_FRAMEBUFFER_WIDTH, &fb_width);
  glGetIntegerv(GL_MAX_FRAMEBUFFER_HEIGHT, &fb_height);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
  max_size_ = std::min({texture_size, renderbuffer_size, fb_width, fb_height,
                        viewport[0], viewport[1]});
  if (max_atlas_size > 0) max_size_ = std::min(max_size_, max_atlas_size);
  GLint64 ssbo_size = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &ssbo_size);
  max_skin_bytes_ = long(std::min<GLint64>(ssbo_size, 1L << 30));
  CheckGl("querying limits");

  try {
    depth_program_ = LinkProgram(
        {CompileShader(GL_VERTEX_SHADER, Header("") + kVertexShader, "vertex"),
         CompileShader(GL_FRAGMENT_SHADER, Header("") + kFragmentShader,
                       "fragment")},
        "depth");
    label_program_ = LinkProgram(
        {CompileShader(GL_VERTEX_SHADER, Header("") + kVertexShader, "vertex"),
         CompileShader(GL_FRAGMENT_SHADER,
                       Header("#define WITH_LABELS 1\n") + kFragmentShader,
                       "fragment (labels)")},
        "depth + labels");
    energy_program_ = LinkProgram(
        {CompileShader(
            GL_COMPUTE_SHADER,
            Header(StrCat("#define GROUP_SIZE ", kEnergyGroupSize, "\n")) +
                kEnergyShader,
            "energy compute")},
        "energy");
    energy_sum_program_ = LinkProgram(
        {CompileShader(GL_COMPUTE_SHADER, Header("") + kEnergySumShader,
                       "energy sum compute")},
        "energy sum");

    glCreateVertexArrays(1, &vao_);
    glCreateFramebuffers(1, &framebuffer_);
    CheckGl("creating the renderer");
  } catch (...) {
    DeleteObjects();
    throw;
  }
}

EglRenderer::~EglRenderer() {
  try {
    EglContext::ScopedCurrent current(*context_);
    DeleteObjects();
  } catch (...) {
    // The context goes with context_; nothing else to release.
  }
}

void EglRenderer::DeleteObjects() {
  for (GLuint* program : {&depth_program_, &label_program_, &energy_program_,
                          &energy_sum_program_}) {
    if (*program) glDeleteProgram(*program);
    *program = 0;
  }
  for (GLuint* buffer :
       {&position_buffer_, &joint_buffer_, &weight_buffer_, &index_buffer_,
        &label_buffer_, &skin_buffer_, &energy_buffer_, &sum_buffer_}) {
    glDeleteBuffers(1, buffer);
    *buffer = 0;
  }
  skin_capacity_ = energy_capacity_ = sum_capacity_ = 0;
  GLuint textures[] = {depth_texture_, label_texture_, observed_texture_};
  glDeleteTextures(3, textures);
  depth_texture_ = label_texture_ = observed_texture_ = 0;
  glDeleteRenderbuffers(1, &depth_renderbuffer_);
  depth_renderbuffer_ = 0;
  glDeleteFramebuffers(1, &framebuffer_);
  framebuffer_ = 0;
  glDeleteVertexArrays(1, &vao_);
  vao_ = 0;
}

void EglRenderer::SetMesh(const HandMesh& mesh) {
  const int num_vertices = mesh.NumVertices();
  const int num_triangles = mesh.NumTriangles();
  HT_CHECK(num_vertices > 0 && num_triangles > 0,
           "SetMesh: the mesh is empty (", num_vertices, " vertices, ",
           num_triangles, " triangles)");
  HT_CHECK(
      mesh.joints.cols() == num_vertices && mesh.weights.cols() == num_vertices,
      "SetMesh: joints/weights must have ", num_vertices, " columns, got ",
      mesh.joints.cols(), "/", mesh.weights.cols());
  HT_CHECK(mesh.triangle_labels.empty() ||
               mesh.triangle_labels.size() == size_t(num_triangles),
           "SetMesh: triangle_labels must be empty (all 0) or have ",
           num_triangles, " entries, got ", mesh.triangle_labels.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    HT_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < num_vertices,
             "SetMesh: triangle index out of range [0, ", num_vertices,
             "): ", t.transpose());
  }
  HT_CHECK(mesh.joints.size() == 0 || mesh.joints.minCoeff() >= 0,
           "SetMesh: negative joint index");
  const int min_num_joints = mesh.joints.maxCoeff() + 1;

  // Uploaded in the mesh's own order: triangles should already be ordered
  // for vertex-cache locality (the mesh builder does so); gl_PrimitiveID is
  // the triangle index.
  std::vector<GLuint> labels(num_triangles, 0);
  std::copy(mesh.triangle_labels.begin(), mesh.triangle_labels.end(),
            labels.begin());

  EglContext::ScopedCurrent current(*context_);
  have_mesh_ = false;
  GLuint buffers[] = {position_buffer_, joint_buffer_, weight_buffer_,
                      index_buffer_, label_buffer_};
  glDeleteBuffers(5, buffers);
  glCreateBuffers(1, &position_buffer_);
  glCreateBuffers(1, &joint_buffer_);
  glCreateBuffers(1, &weight_buffer_);
  glCreateBuffers(1, &index_buffer_);
  glCreateBuffers(1, &label_buffer_);
  static_assert(sizeof(Eigen::Vector3i) == 3 * sizeof(GLuint));
  static_assert(kMaxInfluences == 4, "the vertex shader reads ivec4 / vec4");
  glNamedBufferStorage(position_buffer_,
                       GLsizeiptr(sizeof(float)) * 3 * num_vertices,
                       mesh.rest_vertices.data(), 0);
  glNamedBufferStorage(
      joint_buffer_,
      GLsizeiptr(sizeof(int32_t)) * kMaxInfluences * num_vertices,
      mesh.joints.data(), 0);
  glNamedBufferStorage(
      weight_buffer_, GLsizeiptr(sizeof(float)) * kMaxInfluences * num_vertices,
      mesh.weights.data(), 0);
  glNamedBufferStorage(index_buffer_,
                       GLsizeiptr(sizeof(GLuint)) * 3 * num_triangles,
                       mesh.triangles.data(), 0);
  glNamedBufferStorage(label_buffer_,
                       GLsizeiptr(sizeof(GLuint) * labels.size()),
                       labels.data(), 0);

  glVertexArrayVertexBuffer(vao_, 0, position_buffer_, 0, 3 * sizeof(float));
  glVertexArrayAttribFormat(vao_, kPositionAttrib, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao_, kPositionAttrib, 0);
  glEnableVertexArrayAttrib(vao_, kPositionAttrib);
  glVertexArrayVertexBuffer(vao_, 1, joint_buffer_, 0, 4 * sizeof(int32_t));
  glVertexArrayAttribIFormat(vao_, kJointsAttrib, 4, GL_INT, 0);
  glVertexArrayAttribBinding(vao_, kJointsAttrib, 1);
  glEnableVertexArrayAttrib(vao_, kJointsAttrib);
  glVertexArrayVertexBuffer(vao_, 2, weight_buffer_, 0, 4 * sizeof(float));
  glVertexArrayAttribFormat(vao_, kWeightsAttrib, 4, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao_, kWeightsAttrib, 2);
  glEnableVertexArrayAttrib(vao_, kWeightsAttrib);
  glVertexArrayElementBuffer(vao_, index_buffer_);
  CheckGl("SetMesh");
  num_triangles_ = num_triangles;
  min_num_joints_ = min_num_joints;
  have_mesh_ = true;
}

void EglRenderer::CheckInputs(const RenderView& view,
                              const PoseBatch& batch) const {
  HT_CHECK(have_mesh_, "EGL renderer: SetMesh must be called before Render");
  const std::string problem = view.Validate();
  HT_CHECK(problem.empty(), "render view: ", problem);
  HT_CHECK(batch.num_poses >= 0, "pose batch: num_poses must be >= 0, got ",
           batch.num_poses);
  HT_CHECK(batch.num_poses == 0 || batch.num_joints >= min_num_joints_,
           "pose batch: num_joints must be >= ", min_num_joints_,
           " (the mesh's joints), got ", batch.num_joints);
  HT_CHECK(batch.matrices.size() ==
               size_t(batch.num_poses) * size_t(std::max(batch.num_joints, 0)),
           "pose batch: expected num_poses * num_joints = ",
           size_t(batch.num_poses) * size_t(std::max(batch.num_joints, 0)),
           " matrices, got ", batch.matrices.size());
  HT_CHECK(view.width <= max_size_ && view.height <= max_size_,
           "render view: ", view.width, "x", view.height,
           " exceeds the OpenGL size limit ", max_size_);
}

AtlasLayout EglRenderer::Layout(const RenderView& view, int num_poses,
                                int num_joints) const {
  AtlasLayout layout;
  layout.cell_width = view.width;
  layout.cell_height = view.height;
  const int max_cols = std::max(1, max_size_ / view.width);
  const int max_rows = std::max(1, max_size_ / view.height);
  // Roughly square atlases keep both sides well inside the limits.
  const int square_cols =
      int(std::ceil(std::sqrt(double(num_poses) * view.height / view.width)));
  layout.cells_per_row =
      std::clamp(square_cols, 1, std::min(max_cols, std::max(num_poses, 1)));
  layout.rows_per_draw = std::min(
      max_rows, (num_poses + layout.cells_per_row - 1) / layout.cells_per_row);
  layout.rows_per_draw = std::max(layout.rows_per_draw, 1);
  const long pose_bytes = 12L * sizeof(float) * std::max(num_joints, 1);
  const long max_skin_poses = max_skin_bytes_ / pose_bytes;
  HT_CHECK(max_skin_poses >= 1, "EGL renderer: one pose of ", num_joints,
           " joints exceeds GL_MAX_SHADER_STORAGE_BLOCK_SIZE");
  layout.cells_per_draw =
      int(std::min<long>({long(layout.cells_per_row) * layout.rows_per_draw,
                          max_skin_poses, long(kMaxWorkGroups)}));
  return layout;
}

void EglRenderer::UploadSkinMatrices(const PoseBatch& batch, int first,
                                     int count) {
  const size_t num_matrices = size_t(count) * batch.num_joints;
  const SkinMatrix* matrices = batch.Pose(first);
  staging_.resize(12 * num_matrices);
  for (size_t m = 0; m < num_matrices; ++m) {
    const SkinMatrix& matrix = matrices[m];
    float* rows = staging_.data() + 12 * m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) rows[4 * r + c] = matrix(r, c);
    }
  }
  const GLsizeiptr bytes = GLsizeiptr(staging_.size() * sizeof(float));
  EnsureBuffer(bytes, GL_DYNAMIC_STORAGE_BIT, &skin_buffer_, &skin_capacity_);
  glNamedBufferSubData(skin_buffer_, 0, bytes, staging_.data());
  CheckGl("uploading skin matrices");
}

void EglRenderer::EnsureBuffer(GLsizeiptr bytes, GLbitfield flags,
                               GLuint* buffer, GLsizeiptr* capacity) {
  if (bytes <= *capacity) return;
  glDeleteBuffers(1, buffer);
  glCreateBuffers(1, buffer);
  *capacity = std::max<GLsizeiptr>(bytes, 2 * *capacity);
  glNamedBufferStorage(*buffer, *capacity, nullptr, flags);
}

void EglRenderer::EnsureAtlas(int width, int height) {
  if (width <= atlas_width_ && height <= atlas_height_) return;
  const int new_width = std::max(width, atlas_width_);
  const int new_height = std::max(height, atlas_height_);
  GLuint textures[] = {depth_texture_, label_texture_};
  glDeleteTextures(2, textures);
  glDeleteRenderbuffers(1, &depth_renderbuffer_);
  glCreateTextures(GL_TEXTURE_2D, 1, &depth_texture_);
  glTextureStorage2D(depth_texture_, 1, GL_R32F, new_width, new_height);
  glCreateTextures(GL_TEXTURE_2D, 1, &label_texture_);
  glTextureStorage2D(label_texture_, 1, GL_R8UI, new_width, new_height);
  for (GLuint t : {depth_texture_, label_texture_}) {
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  glCreateRenderbuffers(1, &depth_renderbuffer_);
  glNamedRenderbufferStorage(depth_renderbuffer_, GL_DEPTH_COMPONENT32F,
                             new_width, new_height);
  glNamedFramebufferTexture(framebuffer_, GL_COLOR_ATTACHMENT0, depth_texture_,
                            0);
  glNamedFramebufferTexture(framebuffer_, GL_COLOR_ATTACHMENT1, label_texture_,
                            0);
  glNamedFramebufferRenderbuffer(framebuffer_, GL_DEPTH_ATTACHMENT,
                                 GL_RENDERBUFFER, depth_renderbuffer_);
  const GLenum status =
      glCheckNamedFramebufferStatus(framebuffer_, GL_DRAW_FRAMEBUFFER);
  CheckGl("allocating the atlas");
  HT_CHECK(status == GL_FRAMEBUFFER_COMPLETE, "OpenGL: atlas framebuffer ",
           new_width, "x", new_height, " incomplete (status 0x", std::hex,
           status, ")");
  atlas_width_ = new_width;
  atlas_height_ = new_height;
}

void EglRenderer::DrawCells(const RenderView& view, const AtlasLayout& layout,
                            int num_joints, int count, bool with_labels) {
  const int rows = (count + layout.cells_per_row - 1) / layout.cells_per_row;
  const int width = layout.cells_per_row * layout.cell_width;
  const int height = rows * layout.cell_height;
  EnsureAtlas(width, height);

  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer_);
  const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glNamedFramebufferDrawBuffers(framebuffer_, with_labels ? 2 : 1,
                                draw_buffers);
  glViewport(0, 0, width, height);
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 0, width, height);
  glDepthMask(GL_TRUE);
  const GLfloat background[4] = {options_.background_depth, 0.0f, 0.0f, 0.0f};
  glClearNamedFramebufferfv(framebuffer_, GL_COLOR, 0, background);
  if (with_labels) {
    const GLuint zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferuiv(framebuffer_, GL_COLOR, 1, zero);
  }
  const GLfloat far_depth = 1.0f;
  glClearNamedFramebufferfv(framebuffer_, GL_DEPTH, 0, &far_depth);

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_CLAMP);
  if (options_.cull_back_faces) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    // Window y runs with image y (down), so front faces, negative signed
    // area in pixel coordinates, wind clockwise in GL's terms.
    glFrontFace(GL_CW);
  } else {
    glDisable(GL_CULL_FACE);
  }
  for (int i = 0; i < 4; ++i) glEnable(GL_CLIP_DISTANCE0 + i);

  // Off-centre pinhole of the output camera. Window x = u + 0.5 for image
  // coordinate u, so NDC x = 2 (u + 0.5) / W - 1 with u = fx X / Z + cx,
  // i.e. clip x = (2 fx / W) X + (2 (cx + 0.5) / W - 1) Z with w = Z; the
  // same for y without a flip.
  const CameraIntrinsics out = view.OutputCamera();
  const double n = out.min_depth, f = out.max_depth;
  const float proj[4] = {float(2.0 * out.fx / out.width),
                         float(2.0 * (out.cx + 0.5) / out.width - 1.0),
                         float(2.0 * out.fy / out.height),
                         float(2.0 * (out.cy + 0.5) / out.height - 1.0)};
  const float proj_z[2] = {float((f + n) / (f - n)),
                           float(-2.0 * f * n / (f - n))};
  const GLuint program = with_labels ? label_program_ : depth_program_;
  glUseProgram(program);
  glUniform1i(0, num_joints);
  glUniform1i(1, layout.cells_per_row);
  glUniform4fv(2, 1, proj);
  glUniform2fv(3, 1, proj_z);
  glUniform2f(4, float(layout.cell_width) / float(width),
              float(layout.cell_height) / float(height));
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kSkinBinding, skin_buffer_);
  if (with_labels) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kLabelBinding, label_buffer_);
  }
  glBindVertexArray(vao_);
  glDrawElementsInstanced(GL_TRIANGLES, 3 * num_triangles_, GL_UNSIGNED_INT,
                          nullptr, count);
  glBindVertexArray(0);
  for (int i = 0; i < 4; ++i) glDisable(GL_CLIP_DISTANCE0 + i);
  CheckGl("drawing the atlas");
}

void EglRenderer::Render(const RenderView& view, const PoseBatch& batch,
                         std::vector<DepthImage>* depths,
                         std::vector<LabelImage>* labels) {
  HT_CHECK(depths != nullptr, "Render: depths must not be null");
  CheckInputs(view, batch);
  const int num_poses = batch.num_poses;
  depths->assign(num_poses, DepthImage(view.width, view.height));
  if (labels) labels->assign(num_poses, LabelImage(view.width, view.height));
  if (num_poses == 0) return;

  EglContext::ScopedCurrent current(*context_);
  const AtlasLayout layout = Layout(view, num_poses, batch.num_joints);
  const int w = view.width, h = view.height;
  for (int first = 0; first < num_poses; first += layout.cells_per_draw) {
    const int count = std::min(layout.cells_per_draw, num_poses - first);
    UploadSkinMatrices(batch, first, count);
    DrawCells(view, layout, batch.num_joints, count, labels != nullptr);
    const int rows = (count + layout.cells_per_row - 1) / layout.cells_per_row;
    const int width = layout.cells_per_row * w;
    const int height = rows * h;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    glNamedFramebufferReadBuffer(framebuffer_, GL_COLOR_ATTACHMENT0);
    staging_.resize(size_t(width) * height);
    glReadnPixels(0, 0, width, height, GL_RED, GL_FLOAT,
                  GLsizei(staging_.size() * sizeof(float)), staging_.data());
    if (labels) {
      glNamedFramebufferReadBuffer(framebuffer_, GL_COLOR_ATTACHMENT1);
      label_staging_.resize(size_t(width) * height);
      glReadnPixels(0, 0, width, height, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                    GLsizei(label_staging_.size()), label_staging_.data());
    }
    CheckGl("reading back the atlas");
    for (int k = 0; k < count; ++k) {
      const size_t x0 = size_t(k % layout.cells_per_row) * w;
      const size_t y0 = size_t(k / layout.cells_per_row) * h;
      DepthImage& depth = (*depths)[first + k];
      for (int y = 0; y < h; ++y) {
        std::memcpy(depth.data() + size_t(y) * w,
                    staging_.data() + (y0 + y) * width + x0, sizeof(float) * w);
      }
      if (labels) {
        LabelImage& label = (*labels)[first + k];
        for (int y = 0; y < h; ++y) {
          std::memcpy(label.data() + size_t(y) * w,
                      label_staging_.data() + (y0 + y) * width + x0, w);
        }
      }
    }
  }
}

void EglRenderer::Energies(const RenderView& view, const PoseBatch& batch,
                           const DepthImage& observed,
                           std::vector<float>* energies) {
  HT_CHECK(energies != nullptr, "Energies: energies must not be null");
  CheckInputs(view, batch);
  HT_CHECK(observed.width() == view.width && observed.height() == view.height,
           "Energies: observed image is ", observed.width(), "x",
           observed.height(), ", the view is ", view.width, "x", view.height);
  const int num_poses = batch.num_poses;
  energies->assign(num_poses, 0.0f);
  if (num_poses == 0) return;

  EglContext::ScopedCurrent current(*context_);
  if (observed_width_ != view.width || observed_height_ != view.height) {
    glDeleteTextures(1, &observed_texture_);
    glCreateTextures(GL_TEXTURE_2D, 1, &observed_texture_);
    glTextureStorage2D(observed_texture_, 1, GL_R32F, view.width, view.height);
    glTextureParameteri(observed_texture_, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(observed_texture_, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    observed_width_ = view.width;
    observed_height_ = view.height;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTextureSubImage2D(observed_texture_, 0, 0, 0, view.width, view.height,
                      GL_RED, GL_FLOAT, observed.data());
  // Large views split each cell's sum over several work groups.
  const int pixels = view.width * view.height;
  const int slices =
      std::min((pixels + kEnergyPixelsPerGroup - 1) / kEnergyPixelsPerGroup,
               kMaxWorkGroups);
  const int pixels_per_slice = (pixels + slices - 1) / slices;
  const GLsizeiptr bytes = GLsizeiptr(sizeof(float)) * num_poses;
  EnsureBuffer(bytes, 0, &energy_buffer_, &energy_capacity_);
  if (slices > 1) {
    EnsureBuffer(bytes * slices, 0, &sum_buffer_, &sum_capacity_);
  }
  CheckGl("uploading the observed image");

  const AtlasLayout layout = Layout(view, num_poses, batch.num_joints);
  for (int first = 0; first < num_poses; first += layout.cells_per_draw) {
    const int count = std::min(layout.cells_per_draw, num_poses - first);
    UploadSkinMatrices(batch, first, count);
    DrawCells(view, layout, batch.num_joints, count, false);
    glUseProgram(energy_program_);
    glUniform2i(0, view.width, view.height);
    glUniform1i(1, layout.cells_per_row);
    glUniform1i(2, first);
    glUniform1f(3, options_.truncation);
    glUniform1i(4, slices);
    glUniform1i(5, pixels_per_slice);
    glBindTextureUnit(0, depth_texture_);
    glBindTextureUnit(1, observed_texture_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kSumBinding,
                     slices > 1 ? sum_buffer_ : energy_buffer_);
    glDispatchCompute(GLuint(slices), GLuint(count), 1);
    glBindTextureUnit(0, 0);
    glBindTextureUnit(1, 0);
    CheckGl("reducing energies");
  }
  if (slices > 1) {
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    glUseProgram(energy_sum_program_);
    glUniform1i(0, num_poses);
    glUniform1i(1, slices);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kSumBinding, sum_buffer_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kEnergyBinding, energy_buffer_);
    glDispatchCompute(GLuint((num_poses + 63) / 64), 1, 1);
    CheckGl("summing energy slices");
  }
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetNamedBufferSubData(energy_buffer_, 0, bytes, energies->data());
  CheckGl("reading back energies");
}

}  // namespace

EglProbe ProbeEgl() {
  EglProbe probe;
  try {
    std::unique_ptr<EglContext> context = EglContext::Create();
    probe.platform = context->platform();
    EglContext::ScopedCurrent current(*context);
    const std::string vendor = GlString(GL_VENDOR);
    const std::string renderer = GlString(GL_RENDERER);
    const std::string problem = CheckGlVersion();
    if (!problem.empty()) {
      probe.description = StrCat(vendor, " / ", renderer, ": ", problem);
      return probe;
    }
    probe.available = true;
    probe.hardware =
        !context->software_device() && !IsSoftwareRenderer(renderer);
    probe.description = StrCat(vendor, " / ", renderer);
  } catch (const std::exception& e) {
    probe.available = false;
    probe.hardware = false;
    probe.description = e.what();
  } catch (...) {
    probe.available = false;
    probe.hardware = false;
    probe.description = "EGL probe failed with an unknown exception";
  }
  return probe;
}

std::unique_ptr<DepthRenderer> CreateEglRenderer(
    const RendererOptions& options) {
  return std::make_unique<EglRenderer>(options, 0);
}

namespace internal {

std::unique_ptr<DepthRenderer> CreateEglRendererWithAtlasLimit(
    const RendererOptions& options, int max_atlas_size) {
  return std::make_unique<EglRenderer>(options, max_atlas_size);
}

}  // namespace internal

}  // namespace handtrack
