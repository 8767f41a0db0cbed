#include "handtrack/hand/mesh_io.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/SVD>
#include <algorithm>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>
#include <utility>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

// Material name of files written by ExportGlb: format name and version;
// it also says that TEXCOORD_0.u holds the vertex part labels.
constexpr char kFormatMaterialName[] = "handtrack_hand_v1";
constexpr char kFormatPrefix[] = "handtrack_hand_v";
constexpr char kMeshNodeName[] = "hand_mesh";
// Tolerance on the sum of a vertex's raw skin weights.
constexpr double kWeightSumTolerance = 1e-3;
// Joints closer than this (metres) cannot define a frame direction.
constexpr double kMinJointDistance = 1e-6;

Matrix4d ToEigen(const aiMatrix4x4& m) {
  Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4,
      m.d1, m.d2, m.d3, m.d4;
  return out;
}

aiMatrix4x4 ToAssimp(const Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();
  return aiMatrix4x4(f(0, 0), f(0, 1), f(0, 2), f(0, 3), f(1, 0), f(1, 1),
                     f(1, 2), f(1, 3), f(2, 0), f(2, 1), f(2, 2), f(2, 3),
                     f(3, 0), f(3, 1), f(3, 2), f(3, 3));
}

// The rotation nearest to `a` (polar decomposition); false if `a` is
// singular or mirrors.
bool NearestRotation(const Matrix3d& a, Matrix3d* rotation) {
  if (!(a.determinant() > 1e-12 * std::pow(a.norm(), 3))) return false;
  const Eigen::JacobiSVD<Matrix3d> svd(
      a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  *rotation = svd.matrixU() * svd.matrixV().transpose();
  return true;
}

// ---------------------------------------------------------------- export

std::vector<Eigen::Vector3f> VertexNormals(const HandMesh& mesh) {
  std::vector<Eigen::Vector3f> normals(mesh.NumVertices(),
                                       Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.rest_vertices.col(t[0]);
    const Eigen::Vector3f n = (mesh.rest_vertices.col(t[1]) - a)
                                  .cross(mesh.rest_vertices.col(t[2]) - a);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;  // area weighted
  }
  for (Eigen::Vector3f& n : normals) {
    const float norm = n.norm();
    n = norm > 0.0f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f::UnitZ();
  }
  return normals;
}

// Builds the scene ExportGlb writes (see mesh_io.h). Nothing here throws
// once allocation starts; the scene owns everything it points to.
std::unique_ptr<aiScene> BuildScene(const HandModel& model) {
  const Skeleton& skeleton = model.skeleton;
  const HandMesh& mesh = model.mesh;
  const int n = skeleton.NumJoints();
  const int m = mesh.NumVertices();
  const auto& rest = skeleton.model_from_joint_rest;

  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode(model.name);
  std::vector<aiNode*> nodes(n);
  std::vector<std::vector<aiNode*>> children(n + 1);  // [n]: the root's
  for (int j = 0; j < n; ++j) {
    const int parent = skeleton.joints[j].parent;
    nodes[j] = new aiNode(skeleton.joints[j].name);
    const Eigen::Isometry3d parent_from_joint =
        parent < 0 ? rest[j] : rest[parent].inverse() * rest[j];
    nodes[j]->mTransformation = ToAssimp(parent_from_joint.matrix());
    children[parent < 0 ? n : parent].push_back(nodes[j]);
  }
  aiNode* mesh_node = new aiNode(kMeshNodeName);
  mesh_node->mNumMeshes = 1;
  mesh_node->mMeshes = new unsigned int[1]{0};
  children[n].push_back(mesh_node);
  for (int k = 0; k <= n; ++k) {
    aiNode* node = k == n ? scene->mRootNode : nodes[k];
    if (!children[k].empty()) {
      node->addChildren(static_cast<unsigned int>(children[k].size()),
                        children[k].data());
    }
  }

  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial };
  const aiString material_name(kFormatMaterialName);
  scene->mMaterials[0]->AddProperty(&material_name, AI_MATKEY_NAME);

  aiMesh* out = new aiMesh;
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh* [1] { out };
  out->mName = aiString(kMeshNodeName);
  out->mMaterialIndex = 0;
  out->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out->mNumVertices = static_cast<unsigned int>(m);
  out->mVertices = new aiVector3D[m];
  out->mNormals = new aiVector3D[m];
  out->mTextureCoords[0] = new aiVector3D[m];
  out->mNumUVComponents[0] = 2;
  const std::vector<Eigen::Vector3f> normals = VertexNormals(mesh);
  for (int v = 0; v < m; ++v) {
    const auto p = mesh.rest_vertices.col(v);
    out->mVertices[v] = aiVector3D(p.x(), p.y(), p.z());
    out->mNormals[v] =
        aiVector3D(normals[v].x(), normals[v].y(), normals[v].z());
    out->mTextureCoords[0][v] =
        aiVector3D(static_cast<float>(mesh.vertex_labels[v]), 0.0f, 0.0f);
  }
  out->mNumFaces = static_cast<unsigned int>(mesh.NumTriangles());
  out->mFaces = new aiFace[out->mNumFaces];
  for (int t = 0; t < mesh.NumTriangles(); ++t) {
    aiFace& face = out->mFaces[t];
    face.mNumIndices = 3;
    face.mIndices = new unsigned int[3];
    for (int k = 0; k < 3; ++k) {
      face.mIndices[k] = static_cast<unsigned int>(mesh.triangles[t][k]);
    }
  }

  // One bone per joint that weights some vertex: assimp drops the others.
  std::vector<std::vector<aiVertexWeight>> weights(n);
  for (int v = 0; v < m; ++v) {
    for (int k = 0; k < kMaxInfluences; ++k) {
      if (mesh.weights(k, v) > 0.0f) {
        weights[mesh.joints(k, v)].emplace_back(static_cast<unsigned int>(v),
                                                mesh.weights(k, v));
      }
    }
  }
  std::vector<aiBone*> bones;
  for (int j = 0; j < n; ++j) {
    if (weights[j].empty()) continue;
    aiBone* bone = new aiBone;
    bone->mName = aiString(skeleton.joints[j].name);
    bone->mNumWeights = static_cast<unsigned int>(weights[j].size());
    bone->mWeights = new aiVertexWeight[weights[j].size()];
    std::copy(weights[j].begin(), weights[j].end(), bone->mWeights);
    bone->mOffsetMatrix = ToAssimp(rest[j].inverse().matrix());
    bones.push_back(bone);
  }
  out->mNumBones = static_cast<unsigned int>(bones.size());
  out->mBones = new aiBone*[bones.size()];
  std::copy(bones.begin(), bones.end(), out->mBones);
  return scene;
}

// ---------------------------------------------------------------- import

std::string MaterialName(const aiScene* scene, const aiMesh* mesh) {
  if (mesh->mMaterialIndex >= scene->mNumMaterials) return "";
  aiString name;
  if (scene->mMaterials[mesh->mMaterialIndex]->Get(AI_MATKEY_NAME, name) !=
      AI_SUCCESS) {
    return "";
  }
  return name.C_Str();
}

// Whether `mesh` was written by ExportGlb (labels in TEXCOORD_0.u); throws
// on a handtrack file of another version.
bool IsOwnMesh(const aiScene* scene, const aiMesh* mesh,
               const std::string& source) {
  const std::string name = MaterialName(scene, mesh);
  if (name.rfind(kFormatPrefix, 0) != 0) return false;
  HT_CHECK(name == kFormatMaterialName, source, ": mesh '", mesh->mName.C_Str(),
           "' has material '", name,
           "': unsupported handtrack format version, expected '",
           kFormatMaterialName, "'");
  return mesh->mTextureCoords[0] != nullptr;
}

// A mesh of the scene as instanced by one node.
struct MeshInstance {
  const aiNode* node;
  const aiMesh* mesh;
};

void CollectMeshes(const aiScene* scene, const aiNode* node,
                   std::vector<MeshInstance>* out) {
  for (unsigned int i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
    if ((mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) &&
        mesh->mNumFaces > 0 && mesh->mNumVertices > 0) {
      out->push_back({node, mesh});
    }
  }
  for (unsigned int i = 0; i < node->mNumChildren; ++i) {
    CollectMeshes(scene, node->mChildren[i], out);
  }
}

void CollectGlobals(const aiNode* node, const Matrix4d& parent_global,
                    std::unordered_map<const aiNode*, Matrix4d>* globals) {
  const Matrix4d global = parent_global * ToEigen(node->mTransformation);
  (*globals)[node] = global;
  for (unsigned int i = 0; i < node->mNumChildren; ++i) {
    CollectGlobals(node->mChildren[i], global, globals);
  }
}

// Everything ImportRiggedMesh reads from the scene, in file units.
class RigReader {
 public:
  RigReader(const aiScene* scene, const RigMap& rig,
            const std::string& source) {
    CollectGlobals(scene->mRootNode, Matrix4d::Identity(), &globals_);
    const auto& defs = HandJointDefs();
    joint_nodes_.resize(defs.size());
    for (size_t j = 0; j < defs.size(); ++j) {
      const std::string& node_name = rig.joint_to_node.at(defs[j].name);
      const aiNode* node = scene->mRootNode->FindNode(node_name.c_str());
      HT_CHECK(node != nullptr, source, ": rig map joint '", defs[j].name,
               "' names node '", node_name, "', which the file does not have");
      joint_nodes_[j] = node;
      joint_of_node_[node] = static_cast<int>(j);
    }
  }

  // The joint of `node` or of its nearest mapped ancestor; -1 if none.
  int MappedJoint(const aiNode* node) const {
    for (; node != nullptr; node = node->mParent) {
      const auto it = joint_of_node_.find(node);
      if (it != joint_of_node_.end()) return it->second;
    }
    return -1;
  }

  const Matrix4d& Global(const aiNode* node) const { return globals_.at(node); }

  // Records the bind pose of a bone's node (the first mesh's wins).
  void AddBind(const aiNode* node, const Matrix4d& root_from_bone) {
    binds_.emplace(node, root_from_bone);
  }

  // Rest frame of joint j in the root frame, file units (see mesh_io.h).
  Matrix4d JointFrame(int j) const {
    const aiNode* node = joint_nodes_[j];
    const auto own = binds_.find(node);
    if (own != binds_.end()) return own->second;
    for (const aiNode* a = node->mParent; a != nullptr; a = a->mParent) {
      const auto it = binds_.find(a);
      if (it != binds_.end()) {
        return it->second * Global(a).inverse() * Global(node);
      }
    }
    return Global(node);
  }

  const aiNode* JointNode(int j) const { return joint_nodes_[j]; }

 private:
  std::unordered_map<const aiNode*, Matrix4d> globals_;
  std::vector<const aiNode*> joint_nodes_;
  std::unordered_map<const aiNode*, int> joint_of_node_;
  std::unordered_map<const aiNode*, Matrix4d> binds_;
};

// Unit vector from a to b; throws naming the joints if they coincide.
Vector3d Direction(const std::vector<Vector3d>& positions, int a, int b,
                   const std::string& source) {
  const Vector3d d = positions[b] - positions[a];
  const auto& defs = HandJointDefs();
  HT_CHECK(d.norm() > kMinJointDistance, source, ": joints '", defs[a].name,
           "' and '", defs[b].name, "' coincide (distance ", d.norm(),
           " m); joint_frames \"positions\" needs distinct joints");
  return d.normalized();
}

// The frame whose y is `y` and whose x is `x_hint` made orthogonal to y.
Matrix3d FrameFromYAndX(const Vector3d& y, const Vector3d& x_hint,
                        const std::string& what, const std::string& source) {
  const Vector3d x = x_hint - x_hint.dot(y) * y;
  HT_CHECK(x.norm() > 1e-6, source, ": ", what,
           " is parallel to the palm's x axis; cannot build its frame");
  Matrix3d r;
  r.col(0) = x.normalized();
  r.col(1) = y;
  r.col(2) = r.col(0).cross(y);
  return r;
}

// Joint frames rebuilt from joint positions (RigMap::joint_frames ==
// "positions"; see mesh_io.h).
std::vector<Matrix3d> FramesFromPositions(const std::vector<Vector3d>& p,
                                          double thumb_roll_deg,
                                          const std::string& source) {
  const auto& defs = HandJointDefs();
  const int n = static_cast<int>(defs.size());
  const int wrist = FindJoint("wrist");
  const Vector3d y = Direction(p, wrist, FindJoint("middle_mcp"), source);
  const Vector3d to_index = p[FindJoint("index_mcp")] - p[wrist];
  const Vector3d to_little = p[FindJoint("little_mcp")] - p[wrist];
  Vector3d z = to_index.cross(to_little);
  z -= z.dot(y) * y;
  HT_CHECK(z.norm() > 1e-12, source,
           ": wrist, index_mcp and little_mcp are collinear; cannot build "
           "the palm frame");
  z.normalize();
  Matrix3d palm;
  palm.col(0) = y.cross(z);
  palm.col(1) = y;
  palm.col(2) = z;

  std::vector<int> first_child(n, -1);
  for (int j = n - 1; j >= 0; --j) {
    if (defs[j].parent >= 0) first_child[defs[j].parent] = j;
  }
  const double roll = thumb_roll_deg * M_PI / 180.0;
  std::vector<Matrix3d> frames(n, palm);
  for (int j = 0; j < n; ++j) {
    if (defs[j].digit < 0) continue;  // forearm and wrist: the palm frame
    if (first_child[j] < 0) {
      frames[j] = frames[defs[j].parent];  // tip
      continue;
    }
    const Vector3d bone = Direction(p, j, first_child[j], source);
    frames[j] = FrameFromYAndX(bone, palm.col(0),
                               "bone of joint '" + defs[j].name + "'", source);
    if (defs[j].digit == 0) {
      frames[j] = Eigen::AngleAxisd(roll, bone).toRotationMatrix() * frames[j];
    }
  }
  return frames;
}

// Influences of one vertex: (joint, weight), summed per joint.
using Influences = std::vector<std::pair<int, double>>;

void AddInfluence(int joint, double weight, Influences* influences) {
  for (auto& [j, w] : *influences) {
    if (j == joint) {
      w += weight;
      return;
    }
  }
  influences->emplace_back(joint, weight);
}

int DerivedLabel(int joint) {
  const auto& defs = HandJointDefs();
  while (defs[joint].part_label == kLabelBackground &&
         defs[joint].parent >= 0) {
    joint = defs[joint].parent;
  }
  return defs[joint].part_label;
}

}  // namespace

std::string RigMap::Validate() const {
  const auto& defs = HandJointDefs();
  std::set<std::string> joint_names;
  for (const JointDef& def : defs) {
    joint_names.insert(def.name);
    if (joint_to_node.count(def.name) == 0) {
      return StrCat("joint_to_node: joint '", def.name,
                    "' is not mapped; expected every joint of the hand "
                    "skeleton to name a node");
    }
  }
  std::map<std::string, std::string> joint_of_node;
  for (const auto& [joint, node] : joint_to_node) {
    if (joint_names.count(joint) == 0) {
      return StrCat("joint_to_node: '", joint, "' is not a hand joint");
    }
    if (node.empty()) {
      return StrCat("joint_to_node: joint '", joint,
                    "' maps to an empty node name");
    }
    const auto [it, inserted] = joint_of_node.emplace(node, joint);
    if (!inserted) {
      return StrCat("joint_to_node: joints '", it->second, "' and '", joint,
                    "' both map to node '", node,
                    "'; expected one node per joint");
    }
  }
  if (!(std::isfinite(unit_scale) && unit_scale > 0)) {
    return StrCat("unit_scale must be a positive number, got ", unit_scale);
  }
  if (joint_frames != "file" && joint_frames != "positions") {
    return StrCat("joint_frames must be \"file\" or \"positions\", got \"",
                  joint_frames, "\"");
  }
  if (!std::isfinite(thumb_roll_deg)) {
    return StrCat("thumb_roll_deg must be finite, got ", thumb_roll_deg);
  }
  return "";
}

RigMap IdentityRigMap() {
  RigMap rig;
  for (const JointDef& def : HandJointDefs()) {
    rig.joint_to_node[def.name] = def.name;
  }
  rig.joint_frames = "file";
  return rig;
}

namespace {

// assimp 5.2's glTF2 writer leaves the bytes of the binary chunk that no
// bufferView covers (alignment gaps) uninitialized, so the same model gave
// a different file on every run. Sets them to zero: the file's content is
// unchanged and its bytes depend on the model only.
void ZeroGlbGaps(const fs::path& path, const std::string& where) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  HT_CHECK(f, where, ": cannot reopen the exported GLB");
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)),
                          std::istreambuf_iterator<char>());
  auto u32 = [&](size_t at) {
    HT_CHECK(at + 4 <= bytes.size(), where, ": exported GLB is truncated");
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  // Header (magic, version, length), then chunks (length, type, data).
  HT_CHECK(u32(0) == 0x46546C67u, where, ": exported file is not a GLB");
  const size_t json_length = u32(12);
  HT_CHECK(u32(16) == 0x4E4F534Au, where, ": GLB's first chunk is not JSON");
  const size_t bin_header = 20 + json_length;
  if (bin_header + 8 > bytes.size()) return;  // no binary chunk
  const size_t bin_length = u32(bin_header);
  const size_t bin_start = bin_header + 8;
  HT_CHECK(u32(bin_header + 4) == 0x004E4942u &&
               bin_start + bin_length <= bytes.size(),
           where, ": GLB's second chunk is not a valid BIN chunk");
  const nlohmann::json gltf = nlohmann::json::parse(
      bytes.begin() + 20, bytes.begin() + 20 + json_length, nullptr, false);
  HT_CHECK(gltf.is_object(), where, ": GLB's JSON chunk does not parse");
  std::vector<bool> used(bin_length, false);
  for (const auto& view : gltf.value("bufferViews", nlohmann::json::array())) {
    if (view.value("buffer", 0) != 0) continue;
    const size_t offset = view.value("byteOffset", size_t(0));
    const size_t length = view.value("byteLength", size_t(0));
    for (size_t i = offset; i < std::min(bin_length, offset + length); ++i) {
      used[i] = true;
    }
  }
  bool changed = false;
  for (size_t i = 0; i < bin_length; ++i) {
    if (!used[i] && bytes[bin_start + i] != 0) {
      bytes[bin_start + i] = 0;
      changed = true;
    }
  }
  if (!changed) return;
  f.seekp(0);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  f.flush();
  HT_CHECK(f, where, ": cannot rewrite the exported GLB");
}

}  // namespace

void ExportGlb(const HandModel& model, const fs::path& path) {
  const std::string where = "ExportGlb " + path.string();
  model.Validate(where);
  const auto& defs = HandJointDefs();
  const Skeleton& skeleton = model.skeleton;
  HT_CHECK(skeleton.NumJoints() == static_cast<int>(defs.size()), where,
           ": skeleton has ", skeleton.NumJoints(),
           " joints, expected the hand topology's ", defs.size());
  for (size_t j = 0; j < defs.size(); ++j) {
    HT_CHECK(skeleton.joints[j].name == defs[j].name &&
                 skeleton.joints[j].parent == defs[j].parent,
             where, ": skeleton joint ", j, " is '", skeleton.joints[j].name,
             "' with parent ", skeleton.joints[j].parent, ", expected '",
             defs[j].name, "' with parent ", defs[j].parent);
  }
  HT_CHECK(!model.name.empty(), where,
           ": model name is empty; expected a name (stored as the root "
           "node's name)");
  HT_CHECK(model.name != kMeshNodeName, where, ": model name '", model.name,
           "' is reserved for the mesh node");
  for (const JointDef& def : defs) {
    HT_CHECK(model.name != def.name, where, ": model name '", model.name,
             "' equals a joint name; expected a distinct name");
  }
  HandMesh relabelled = model.mesh;
  relabelled.ComputeTriangleLabels();
  HT_CHECK(relabelled.triangle_labels == model.mesh.triangle_labels, where,
           ": triangle labels differ from HandMesh::ComputeTriangleLabels() "
           "of the vertex labels; the GLB stores vertex labels only");

  const std::unique_ptr<aiScene> scene = BuildScene(model);
  WriteFileAtomically(path, [&](const fs::path& tmp_path) {
    Assimp::Exporter exporter;
    // The temporary name keeps the extension, but the format is named here.
    if (exporter.Export(scene.get(), "glb2", tmp_path.string()) != AI_SUCCESS) {
      HT_THROW(where,
               ": assimp glb2 export failed: ", exporter.GetErrorString());
    }
    ZeroGlbGaps(tmp_path, where);
  });
}

// The skeleton of HandJointDefs()' hierarchy in the file's bind pose.
Skeleton RestSkeleton(RigReader& reader, const RigMap& rig,
                      const std::string& source) {
  const auto& defs = HandJointDefs();
  const int n = static_cast<int>(defs.size());
  const double unit = rig.unit_scale;
  Skeleton skeleton;
  skeleton.joints = defs;
  std::vector<Vector3d> positions(n);
  std::vector<Matrix3d> file_rotations(n);
  for (int j = 0; j < n; ++j) {
    const Matrix4d frame = reader.JointFrame(j);
    positions[j] = unit * frame.topRightCorner<3, 1>();
    if (rig.joint_frames == "file") {
      HT_CHECK(NearestRotation(frame.topLeftCorner<3, 3>(), &file_rotations[j]),
               source, ": joint '", defs[j].name, "' (node '",
               reader.JointNode(j)->mName.C_Str(),
               "') has a singular or mirrored frame; expected a rotation, or "
               "use joint_frames \"positions\"");
    }
  }
  const std::vector<Matrix3d> rotations =
      rig.joint_frames == "file"
          ? file_rotations
          : FramesFromPositions(positions, rig.thumb_roll_deg, source);
  skeleton.model_from_joint_rest.resize(n);
  for (int j = 0; j < n; ++j) {
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
    frame.linear() = rotations[j];
    frame.translation() = positions[j];
    skeleton.model_from_joint_rest[j] = frame;
  }

  return skeleton;
}

// What the meshes of a file contribute, in the model frame.
struct ImportedSkin {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Influences> influences;
  std::vector<double> raw_sums;  // of each vertex's skin weights
  std::vector<int> labels;       // -1: derive from the skin
};

// Appends one mesh instance: its vertices (scaled to metres), triangles,
// part labels (own files) and skin influences, checking its weights.
void ReadMeshInstance(const aiScene* scene, const MeshInstance& instance,
                      RigReader& reader, double unit, const std::string& source,
                      ImportedSkin* out) {
  const aiMesh* mesh = instance.mesh;
  const std::string mesh_name = mesh->mName.C_Str();
  const Matrix4d root_from_mesh = reader.Global(instance.node);
  const int offset = static_cast<int>(out->vertices.size());
  const int count = static_cast<int>(mesh->mNumVertices);
  const bool own_mesh = IsOwnMesh(scene, mesh, source);
  for (int v = 0; v < count; ++v) {
    const aiVector3D& a = mesh->mVertices[v];
    const Vector3d p =
        unit * (root_from_mesh * Eigen::Vector4d(a.x, a.y, a.z, 1.0)).head<3>();
    out->vertices.push_back(p.cast<float>());
    int label = -1;
    if (own_mesh) {
      const float u = mesh->mTextureCoords[0][v].x;
      HT_CHECK(u == std::round(u) && u >= 0 && u < NumPartLabels(), source,
               ": mesh '", mesh_name, "' vertex ", v, " has part label ", u,
               " in TEXCOORD_0.u, expected an integer in [0, ", NumPartLabels(),
               ")");
      label = static_cast<int>(u);
    }
    out->labels.push_back(label);
  }
  out->influences.resize(out->vertices.size());
  out->raw_sums.resize(out->vertices.size(), 0.0);
  for (unsigned int f = 0; f < mesh->mNumFaces; ++f) {
    const aiFace& face = mesh->mFaces[f];
    if (face.mNumIndices != 3) continue;
    for (int k = 0; k < 3; ++k) {
      HT_CHECK(face.mIndices[k] < mesh->mNumVertices, source, ": mesh '",
               mesh_name, "' face ", f, " refers to vertex ", face.mIndices[k],
               " of ", mesh->mNumVertices);
    }
    out->triangles.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                offset + static_cast<int>(face.mIndices[1]),
                                offset + static_cast<int>(face.mIndices[2]));
  }

  if (mesh->mNumBones == 0) {
    const int joint = reader.MappedJoint(instance.node);
    HT_CHECK(joint >= 0, source, ": mesh '", mesh_name,
             "' has no bones and its node '", instance.node->mName.C_Str(),
             "' has no ancestor mapped to a joint; expected a skinned mesh");
    for (int v = 0; v < count; ++v) {
      AddInfluence(joint, 1.0, &out->influences[offset + v]);
      out->raw_sums[offset + v] = 1.0;
    }
    return;
  }
  for (unsigned int b = 0; b < mesh->mNumBones; ++b) {
    const aiBone* bone = mesh->mBones[b];
    const std::string bone_name = bone->mName.C_Str();
    const aiNode* bone_node = scene->mRootNode->FindNode(bone->mName.C_Str());
    HT_CHECK(bone_node != nullptr, source, ": bone '", bone_name, "' of mesh '",
             mesh_name, "' has no node in the scene");
    const int joint = reader.MappedJoint(bone_node);
    HT_CHECK(joint >= 0, source, ": bone '", bone_name, "' of mesh '",
             mesh_name,
             "' is weighted, but neither it nor any ancestor node is "
             "mapped to a skeleton joint; expected it in the rig map");
    reader.AddBind(bone_node,
                   root_from_mesh * ToEigen(bone->mOffsetMatrix).inverse());
    for (unsigned int k = 0; k < bone->mNumWeights; ++k) {
      const aiVertexWeight& w = bone->mWeights[k];
      HT_CHECK(w.mVertexId < mesh->mNumVertices, source, ": bone '", bone_name,
               "' of mesh '", mesh_name, "' weights vertex ", w.mVertexId,
               " of ", mesh->mNumVertices);
      HT_CHECK(std::isfinite(w.mWeight) && w.mWeight >= 0, source, ": bone '",
               bone_name, "' of mesh '", mesh_name, "' has weight ", w.mWeight,
               " at vertex ", w.mVertexId, ", expected a finite weight >= 0");
      out->raw_sums[offset + w.mVertexId] += w.mWeight;
      AddInfluence(joint, w.mWeight, &out->influences[offset + w.mVertexId]);
    }
  }
  for (int v = 0; v < count; ++v) {
    const double sum = out->raw_sums[offset + v];
    HT_CHECK(std::abs(sum - 1.0) <= kWeightSumTolerance, source, ": mesh '",
             mesh_name, "' vertex ", v, ": skin weights sum to ", sum,
             ", expected 1 (within ", kWeightSumTolerance,
             "); assimp 5.2 reads weights stored as normalized integers "
             "(unsigned byte / short) as zeros, so store them as floats");
  }
}

namespace {

// The glTF JSON of a .glb (its first chunk) or .gltf file; discarded when
// it does not parse. Throws on a .glb whose header or chunk lengths claim
// more bytes than the file holds: assimp 5.2 allocates what they claim
// (4 GB, found by fuzz/glb_mesh_fuzzer.cc).
nlohmann::json GltfJson(const fs::path& path, const std::string& extension) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)),
                          std::istreambuf_iterator<char>());
  if (extension == ".gltf") return nlohmann::json::parse(bytes, nullptr, false);
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    if (at + 4 <= bytes.size()) std::memcpy(&v, bytes.data() + at, 4);
    return size_t(v);
  };
  auto fail = [&](const auto&... what) {
    HT_THROW("cannot read rigged mesh ", path.string(), ": ", what...);
  };
  // Header (magic, version, length), then chunks (length, type, data).
  if (bytes.size() < 20 || u32(0) != 0x46546C67u) {
    fail("not a GLB file (no glTF binary header)");
  }
  if (u32(8) > bytes.size()) {
    fail("GLB header claims ", u32(8), " bytes, the file has ", bytes.size());
  }
  const size_t total = u32(8), json_length = u32(12);
  if (u32(16) != 0x4E4F534Au || json_length > total - 20) {
    fail("GLB's first chunk is not a JSON chunk within the file");
  }
  const size_t bin_header = 20 + json_length;
  if (bin_header + 8 <= total && u32(bin_header) > total - bin_header - 8) {
    fail("GLB's second chunk claims ", u32(bin_header),
         " bytes, more than the file holds");
  }
  return nlohmann::json::parse(
      bytes.begin() + 20, bytes.begin() + 20 + json_length, nullptr, false);
}

// assimp 5.2's glTF2 importer dereferences a null pointer on skins without
// inverseBindMatrices (optional in glTF 2.0; ExportGlb always writes them),
// found by fuzz/glb_mesh_fuzzer.cc. Such files are rejected before assimp
// reads them.
void CheckGltfForAssimp(const fs::path& path, const std::string& extension) {
  if (extension != ".glb" && extension != ".gltf") return;
  const nlohmann::json gltf = GltfJson(path, extension);
  if (!gltf.is_object()) {
    // rapidjson in assimp accepts what is no JSON (invalid UTF-8, say) and
    // then trips over the damage.
    HT_THROW("cannot read rigged mesh ", path.string(),
             ": the glTF JSON does not parse (glTF requires UTF-8 JSON)");
  }
  const auto skins = gltf.find("skins");
  if (skins == gltf.end() || !skins->is_array()) return;
  const auto accessors = gltf.find("accessors");
  const size_t num_accessors =
      accessors != gltf.end() && accessors->is_array() ? accessors->size() : 0;
  for (size_t k = 0; k < skins->size(); ++k) {
    const nlohmann::json& skin = (*skins)[k];
    const auto ibm =
        skin.is_object() ? skin.find("inverseBindMatrices") : skin.end();
    if (!skin.is_object() || ibm == skin.end() || !ibm->is_number_unsigned() ||
        ibm->get<uint64_t>() >= num_accessors) {
      HT_THROW("cannot read rigged mesh ", path.string(), ": skin ", k,
               " has no valid inverseBindMatrices accessor (assimp 5.2 "
               "cannot import such skins)");
    }
  }
}

}  // namespace

HandModel ImportRiggedMesh(const fs::path& path, const RigMap& rig) {
  const std::string source = path.string();
  const std::string problem = rig.Validate();
  HT_CHECK(problem.empty(), source, ": invalid rig map: ", problem);
  CheckFileExists(path, "rigged mesh");
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  CheckGltfForAssimp(path, extension);

  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(source, aiProcess_Triangulate | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    HT_THROW("cannot read rigged mesh ", source, ": ",
             importer.GetErrorString());
  }
  bool own_file = false;
  for (unsigned int i = 0; i < scene->mNumMeshes; ++i) {
    own_file |= IsOwnMesh(scene, scene->mMeshes[i], source);
  }
  if (extension != ".glb" && extension != ".gltf") {
    // Readers of other formats (Collada, FBX) give every face corner its own
    // vertex; glTF is indexed, and joining could merge distinct vertices.
    scene = importer.ApplyPostProcessing(aiProcess_JoinIdenticalVertices);
    if (scene == nullptr) {
      HT_THROW("cannot read rigged mesh ", source, ": ",
               importer.GetErrorString());
    }
  }

  RigReader reader(scene, rig, source);
  std::vector<MeshInstance> instances;
  CollectMeshes(scene, scene->mRootNode, &instances);
  HT_CHECK(!instances.empty(), source, ": no triangle mesh in the file");

  ImportedSkin skin;
  for (const MeshInstance& instance : instances) {
    ReadMeshInstance(scene, instance, reader, rig.unit_scale, source, &skin);
  }

  HandModel model;
  model.name = own_file ? std::string(scene->mRootNode->mName.C_Str())
                        : path.stem().string();
  if (model.name.empty()) model.name = path.stem().string();

  model.skeleton = RestSkeleton(reader, rig, source);

  // Skin: the largest influences, renormalized.
  HandMesh& mesh = model.mesh;
  const int m = static_cast<int>(skin.vertices.size());
  mesh.rest_vertices.resize(3, m);
  mesh.joints.setZero(kMaxInfluences, m);
  mesh.weights.setZero(kMaxInfluences, m);
  mesh.vertex_labels.resize(m);
  for (int v = 0; v < m; ++v) {
    mesh.rest_vertices.col(v) = skin.vertices[v];
    Influences& inf = skin.influences[v];
    std::sort(inf.begin(), inf.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    const int kept = std::min<int>(kMaxInfluences, inf.size());
    double sum = 0.0;
    for (int k = 0; k < kept; ++k) sum += inf[k].second;
    for (int k = 0; k < kept; ++k) {
      mesh.joints(k, v) = inf[k].first;
      mesh.weights(k, v) = static_cast<float>(inf[k].second / sum);
    }
    mesh.vertex_labels[v] = static_cast<uint8_t>(
        skin.labels[v] >= 0 ? skin.labels[v] : DerivedLabel(inf[0].first));
  }
  mesh.triangles = std::move(skin.triangles);
  mesh.ComputeTriangleLabels();
  model.Validate(source);
  return model;
}

HandModel LoadHandMesh(const fs::path& glb_path) {
  return ImportRiggedMesh(glb_path, IdentityRigMap());
}

}  // namespace handtrack
