#include "handtrack/hand/mesh_io.h"

#include <assimp/material.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

namespace fs = std::filesystem;

// ------------------------------------------------ editing exported scenes

// Reads a file into a scene the caller owns and may edit.
std::unique_ptr<aiScene> ReadScene(const fs::path& path) {
  Assimp::Importer importer;
  if (importer.ReadFile(path.string(), 0) == nullptr) {
    ADD_FAILURE() << importer.GetErrorString();
    return nullptr;
  }
  return std::unique_ptr<aiScene>(importer.GetOrphanedScene());
}

void WriteScene(const aiScene& scene, const fs::path& path) {
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(&scene, "glb2", path.string()), AI_SUCCESS)
      << exporter.GetErrorString();
}

aiMesh* OnlyMesh(aiScene* scene) {
  EXPECT_EQ(scene->mNumMeshes, 1u);
  return scene->mMeshes[0];
}

aiBone* FindBone(aiMesh* mesh, const std::string& name) {
  for (unsigned int b = 0; b < mesh->mNumBones; ++b) {
    if (name == mesh->mBones[b]->mName.C_Str()) return mesh->mBones[b];
  }
  ADD_FAILURE() << "no bone " << name;
  return nullptr;
}

// Moves every other weight of bone `from` onto a new bone `name` with the
// same bind pose, whose node (identity transform) becomes a child of
// `parent`. No vertex gains an influence (glTF keeps 4 per vertex).
void SplitBone(aiScene* scene, const std::string& from, const std::string& name,
               aiNode* parent) {
  aiMesh* mesh = OnlyMesh(scene);
  aiBone* source = FindBone(mesh, from);
  std::vector<aiVertexWeight> kept, moved;
  for (unsigned int k = 0; k < source->mNumWeights; ++k) {
    (k % 2 ? moved : kept).push_back(source->mWeights[k]);
  }
  ASSERT_FALSE(moved.empty());
  std::copy(kept.begin(), kept.end(), source->mWeights);
  source->mNumWeights = static_cast<unsigned int>(kept.size());
  aiBone* bone = new aiBone;
  bone->mName = aiString(name);
  bone->mOffsetMatrix = source->mOffsetMatrix;
  bone->mNumWeights = static_cast<unsigned int>(moved.size());
  bone->mWeights = new aiVertexWeight[moved.size()];
  std::copy(moved.begin(), moved.end(), bone->mWeights);
  aiBone** bones = new aiBone*[mesh->mNumBones + 1];
  std::copy(mesh->mBones, mesh->mBones + mesh->mNumBones, bones);
  bones[mesh->mNumBones] = bone;
  delete[] mesh->mBones;
  mesh->mBones = bones;
  ++mesh->mNumBones;
  aiNode* node = new aiNode(name);
  parent->addChildren(1, &node);
}

// Makes every node a child of the root (transform = its old global one),
// prefixes joint node and bone names, and scales all lengths by `scale`
// (metres -> file units).
void FlattenRenameAndScale(aiScene* scene, const std::string& prefix,
                           float scale) {
  aiNode* root = scene->mRootNode;
  std::vector<aiNode*> nodes;
  std::vector<aiMatrix4x4> globals;
  std::function<void(aiNode*, const aiMatrix4x4&)> collect =
      [&](aiNode* node, const aiMatrix4x4& parent_global) {
        const aiMatrix4x4 global = parent_global * node->mTransformation;
        if (node != root) {
          nodes.push_back(node);
          globals.push_back(global);
        }
        for (unsigned int i = 0; i < node->mNumChildren; ++i) {
          collect(node->mChildren[i], global);
        }
      };
  collect(root, aiMatrix4x4());
  const auto scale_translation = [scale](aiMatrix4x4* m) {
    m->a4 *= scale;
    m->b4 *= scale;
    m->c4 *= scale;
  };
  delete[] root->mChildren;  // the children themselves live on
  root->mChildren = nullptr;
  root->mNumChildren = 0;
  for (size_t i = 0; i < nodes.size(); ++i) {
    aiNode* node = nodes[i];
    delete[] node->mChildren;
    node->mChildren = nullptr;
    node->mNumChildren = 0;
    node->mTransformation = globals[i];
    scale_translation(&node->mTransformation);
    if (node->mNumMeshes == 0) {
      node->mName = aiString(prefix + node->mName.C_Str());
    }
  }
  root->addChildren(static_cast<unsigned int>(nodes.size()), nodes.data());
  aiMesh* mesh = OnlyMesh(scene);
  for (unsigned int v = 0; v < mesh->mNumVertices; ++v) {
    mesh->mVertices[v] *= scale;
  }
  for (unsigned int b = 0; b < mesh->mNumBones; ++b) {
    aiBone* bone = mesh->mBones[b];
    bone->mName = aiString(prefix + bone->mName.C_Str());
    scale_translation(&bone->mOffsetMatrix);
  }
}

RigMap PrefixedRigMap(const std::string& prefix) {
  RigMap rig = IdentityRigMap();
  for (auto& [joint, node] : rig.joint_to_node) node = prefix + node;
  return rig;
}

// ------------------------------------------------------------- fixtures

Eigen::VectorXd RandomPose(Rng& rng) {
  const PoseLayout& layout = PoseLayout::Hand();
  Eigen::VectorXd theta = layout.RestPose();
  for (int k = 0; k < 3; ++k) {
    theta[PoseLayout::kGlobalScale + k] = rng.Uniform(0.9, 1.1);
    theta[PoseLayout::kTranslation + k] = rng.Uniform(-0.2, 0.2);
  }
  PoseLayout::SetRotation(UniformRandomRotation(rng), &theta);
  for (int j = 0; j < static_cast<int>(HandJointDefs().size()); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    theta[offset + kDofScale] = rng.Uniform(0.9, 1.1);
    theta[offset + kDofFlexion] = rng.Uniform(-0.3, 1.2);
    theta[offset + kDofAbduction] = rng.Uniform(-0.3, 0.3);
    theta[offset + kDofTwist] = rng.Uniform(-0.2, 0.2);
  }
  return theta;
}

Eigen::Matrix3Xf Skin(const HandModel& model, const Eigen::VectorXd& theta) {
  const auto frames =
      ForwardKinematics(model.skeleton, PoseLayout::Hand(), theta);
  return LinearBlendSkin(model.mesh, SkinningMatrices(model.skeleton, frames));
}

// Largest vertex distance between the two models' skins over random poses.
double MaxSkinDifference(const HandModel& a, const HandModel& b) {
  EXPECT_EQ(a.mesh.NumVertices(), b.mesh.NumVertices());
  if (a.mesh.NumVertices() != b.mesh.NumVertices()) return 1e9;
  Rng rng(7);
  double worst = 0.0;
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd theta = RandomPose(rng);
    worst = std::max(
        worst,
        double((Skin(a, theta) - Skin(b, theta)).colwise().norm().maxCoeff()));
  }
  return worst;
}

double MaxJointDistance(const HandModel& a, const HandModel& b) {
  double worst = 0.0;
  for (int j = 0; j < a.skeleton.NumJoints(); ++j) {
    worst = std::max(
        worst,
        (a.skeleton.RestPosition(j) - b.skeleton.RestPosition(j)).norm());
  }
  return worst;
}

// Throws unless `call` throws handtrack::Error; returns its message.
std::string ErrorOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a handtrack::Error";
  return "";
}

class MeshIoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    MeshBuildOptions options;
    options.voxel_size = 0.002;
    model_ = new HandModel(BuildHandModel(DefaultHandShape(), options));
    dir_ = new fs::path(fs::temp_directory_path() /
                        StrCat("handtrack_mesh_io_test_", getpid()));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    ExportGlb(*model_, *dir_ / "hand.glb");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete model_;
  }

  static const HandModel& model() { return *model_; }
  static fs::path Path(const std::string& name) { return *dir_ / name; }
  static fs::path Exported() { return Path("hand.glb"); }

 private:
  static HandModel* model_;
  static fs::path* dir_;
};

HandModel* MeshIoTest::model_ = nullptr;
fs::path* MeshIoTest::dir_ = nullptr;

// ----------------------------------------------------------------- tests

TEST_F(MeshIoTest, RoundTripPreservesSkinLabelsAndSkeleton) {
  const HandModel loaded = LoadHandMesh(Exported());
  const HandModel& original = model();
  EXPECT_EQ(loaded.name, original.name);
  ASSERT_EQ(loaded.mesh.NumVertices(), original.mesh.NumVertices());
  ASSERT_EQ(loaded.mesh.NumTriangles(), original.mesh.NumTriangles());
  EXPECT_EQ(loaded.mesh.triangles, original.mesh.triangles);
  EXPECT_EQ(loaded.mesh.vertex_labels, original.mesh.vertex_labels);
  EXPECT_EQ(loaded.mesh.triangle_labels, original.mesh.triangle_labels);
  EXPECT_EQ(loaded.mesh.rest_vertices, original.mesh.rest_vertices);
  EXPECT_LT((loaded.mesh.weights - original.mesh.weights).cwiseAbs().maxCoeff(),
            1e-6f);
  EXPECT_LT(MaxJointDistance(loaded, original), 1e-6);
  for (int j = 0; j < loaded.skeleton.NumJoints(); ++j) {
    EXPECT_EQ(loaded.skeleton.joints[j].parent,
              original.skeleton.joints[j].parent);
    EXPECT_LT((loaded.skeleton.model_from_joint_rest[j].linear() -
               original.skeleton.model_from_joint_rest[j].linear())
                  .norm(),
              1e-6)
        << loaded.skeleton.joints[j].name;
  }
  EXPECT_LT(MaxSkinDifference(loaded, original), 1e-5);
}

// assimp leaves the binary chunk's alignment gaps uninitialized; the
// exporter zeroes them, so a model's file depends on the model only.
TEST_F(MeshIoTest, ExportedBytesOutsideBufferViewsAreZero) {
  std::ifstream in(Exported(), std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 28u);
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  const size_t json_length = u32(12);
  const std::string json(bytes.begin() + 20,
                         bytes.begin() + 20 + long(json_length));
  const size_t bin_start = 20 + json_length + 8;
  const size_t bin_length = u32(20 + json_length);
  // bufferViews' byteOffset / byteLength pairs, read without a JSON parser.
  std::vector<bool> used(bin_length, false);
  size_t views = 0;
  for (size_t at = json.find("\"byteLength\""); at != std::string::npos;
       at = json.find("\"byteLength\"", at + 1)) {
    const size_t open = json.rfind('{', at);
    const std::string view = json.substr(open, json.find('}', at) - open);
    auto number = [&](const std::string& key) -> size_t {
      const size_t k = view.find("\"" + key + "\"");
      return k == std::string::npos
                 ? 0
                 : std::stoul(view.substr(view.find(':', k) + 1));
    };
    if (view.find("\"buffer\"") == std::string::npos) continue;
    ++views;
    const size_t offset = number("byteOffset"), length = number("byteLength");
    for (size_t i = offset; i < std::min(bin_length, offset + length); ++i) {
      used[i] = true;
    }
  }
  ASSERT_GE(views, 5u);  // positions, normals, joints, weights, indices...
  size_t gap = 0, nonzero = 0;
  for (size_t i = 0; i < bin_length; ++i) {
    if (used[i]) continue;
    ++gap;
    nonzero += bytes[bin_start + i] != 0;
  }
  EXPECT_EQ(nonzero, 0u) << gap << " gap bytes";
  // Exporting again gives the same bytes.
  ExportGlb(model(), Path("again.glb"));
  std::ifstream again(Path("again.glb"), std::ios::binary);
  const std::vector<char> bytes2((std::istreambuf_iterator<char>(again)),
                                 std::istreambuf_iterator<char>());
  EXPECT_TRUE(bytes == bytes2);
}

TEST_F(MeshIoTest, ExportHasNestedNamedNodesAndFloatSkin) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  EXPECT_EQ(std::string(scene->mRootNode->mName.C_Str()), model().name);
  const aiNode* tip = scene->mRootNode->FindNode("index_tip");
  ASSERT_NE(tip, nullptr);
  ASSERT_NE(tip->mParent, nullptr);
  EXPECT_EQ(std::string(tip->mParent->mName.C_Str()), "index_dip");
  const aiMesh* mesh = OnlyMesh(scene.get());
  ASSERT_NE(mesh->mTextureCoords[0], nullptr);
  // The weights come back summing to 1: they are stored as floats.
  std::vector<double> sums(mesh->mNumVertices, 0.0);
  for (unsigned int b = 0; b < mesh->mNumBones; ++b) {
    for (unsigned int k = 0; k < mesh->mBones[b]->mNumWeights; ++k) {
      sums[mesh->mBones[b]->mWeights[k].mVertexId] +=
          mesh->mBones[b]->mWeights[k].mWeight;
    }
  }
  for (double s : sums) ASSERT_NEAR(s, 1.0, 1e-6);
}

TEST_F(MeshIoTest, FlatRenamedCentimetreFileImportsWithRigMap) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  FlattenRenameAndScale(scene.get(), "Bip01_", 100.0f);
  WriteScene(*scene, Path("flat_cm.glb"));
  // The flat file's tip nodes are root children: check it really is flat.
  std::unique_ptr<aiScene> reread = ReadScene(Path("flat_cm.glb"));
  ASSERT_TRUE(reread);
  EXPECT_EQ(reread->mRootNode->FindNode("Bip01_index_tip")->mParent,
            reread->mRootNode);

  RigMap rig = PrefixedRigMap("Bip01_");
  rig.unit_scale = 0.01;
  const HandModel loaded = ImportRiggedMesh(Path("flat_cm.glb"), rig);
  EXPECT_EQ(loaded.mesh.vertex_labels, model().mesh.vertex_labels);
  EXPECT_EQ(loaded.mesh.triangle_labels, model().mesh.triangle_labels);
  EXPECT_LT(MaxJointDistance(loaded, model()), 1e-6);
  EXPECT_LT(MaxSkinDifference(loaded, model()), 1e-5);
  for (int j = 0; j < loaded.skeleton.NumJoints(); ++j) {
    EXPECT_EQ(loaded.skeleton.joints[j].parent, HandJointDefs()[j].parent);
  }
  rig.joint_frames = "positions";
  EXPECT_LT(
      MaxJointDistance(ImportRiggedMesh(Path("flat_cm.glb"), rig), model()),
      1e-6);

  // The file's node names are not the joint names.
  EXPECT_NE(ErrorOf([&] {
              LoadHandMesh(Path("flat_cm.glb"));
            }).find("names node 'forearm'"),
            std::string::npos);
}

TEST_F(MeshIoTest, UnmappedBoneFoldsIntoNearestMappedAncestor) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  SplitBone(scene.get(), "wrist", "palm_helper",
            scene->mRootNode->FindNode("wrist"));
  WriteScene(*scene, Path("helper.glb"));
  const HandModel loaded = LoadHandMesh(Path("helper.glb"));
  // Each vertex has the same weight per joint (equal weights may sit in
  // either order).
  for (int v = 0; v < loaded.mesh.NumVertices(); ++v) {
    std::map<int, float> a, b;
    for (int k = 0; k < kMaxInfluences; ++k) {
      if (loaded.mesh.weights(k, v) > 0)
        a[loaded.mesh.joints(k, v)] += loaded.mesh.weights(k, v);
      if (model().mesh.weights(k, v) > 0)
        b[model().mesh.joints(k, v)] += model().mesh.weights(k, v);
    }
    ASSERT_EQ(a.size(), b.size()) << v;
    for (const auto& [j, w] : b) ASSERT_NEAR(a[j], w, 1e-6f) << v;
  }
  EXPECT_LT(MaxSkinDifference(loaded, model()), 1e-5);
}

TEST_F(MeshIoTest, UnmappedBoneWithoutMappedAncestorThrowsNamingIt) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  SplitBone(scene.get(), "wrist", "stray_bone", scene->mRootNode);
  WriteScene(*scene, Path("stray.glb"));
  const std::string message = ErrorOf([&] { LoadHandMesh(Path("stray.glb")); });
  EXPECT_NE(message.find("stray_bone"), std::string::npos) << message;
}

TEST_F(MeshIoTest, RigMapNamingAbsentNodeThrowsNamingJointAndNode) {
  RigMap rig = IdentityRigMap();
  rig.joint_to_node["index_pip"] = "Bone.017";
  const std::string message =
      ErrorOf([&] { ImportRiggedMesh(Exported(), rig); });
  EXPECT_NE(message.find("index_pip"), std::string::npos) << message;
  EXPECT_NE(message.find("Bone.017"), std::string::npos) << message;
  EXPECT_NE(message.find(Exported().string()), std::string::npos) << message;
}

TEST_F(MeshIoTest, WeightsNotSummingToOneThrow) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  aiMesh* mesh = OnlyMesh(scene.get());
  for (unsigned int b = 0; b < mesh->mNumBones; ++b) {
    for (unsigned int k = 0; k < mesh->mBones[b]->mNumWeights; ++k) {
      mesh->mBones[b]->mWeights[k].mWeight *= 0.5f;
    }
  }
  WriteScene(*scene, Path("half_weights.glb"));
  const std::string message =
      ErrorOf([&] { LoadHandMesh(Path("half_weights.glb")); });
  EXPECT_NE(message.find("sum to 0.5"), std::string::npos) << message;
  EXPECT_NE(message.find("normalized integers"), std::string::npos) << message;
}

TEST_F(MeshIoTest, MissingAndUnreadableFilesThrowNamingThePath) {
  const fs::path missing = Path("no_such_hand.glb");
  std::string message = ErrorOf([&] { LoadHandMesh(missing); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;

  const fs::path garbage = Path("garbage.glb");
  std::ofstream(garbage) << "this is not a glTF file";
  message = ErrorOf([&] { LoadHandMesh(garbage); });
  EXPECT_NE(message.find(garbage.string()), std::string::npos) << message;
  EXPECT_NE(message.find("cannot read"), std::string::npos) << message;
  // Then assimp's reason.
  EXPECT_GT(message.size(),
            StrCat("cannot read rigged mesh ", garbage.string(), ": ").size())
      << message;
}

// Found by fuzz/glb_mesh_fuzzer.cc: a skin without inverseBindMatrices
// (here the key misspelt, keeping the chunk lengths) made assimp 5.2's
// glTF2 importer dereference a null pointer.
TEST_F(MeshIoTest, SkinWithoutInverseBindMatricesIsAnError) {
  std::string bytes = ReadTextFile(Exported());
  const size_t at = bytes.find("inverseBindMatrices");
  ASSERT_NE(at, std::string::npos);
  bytes[at + 1] = 'r';
  const fs::path bad = Path("no_ibm.glb");
  std::ofstream(bad, std::ios::binary).write(bytes.data(), bytes.size());
  const std::string message = ErrorOf([&] { LoadHandMesh(bad); });
  EXPECT_NE(message.find(bad.string() + ": skin 0 has no valid "
                                        "inverseBindMatrices accessor"),
            std::string::npos)
      << message;
  // The same key with a byte that is no UTF-8: assimp's lenient parser read
  // it and crashed likewise.
  bytes[at + 1] = 'n';
  bytes[at + 13] = char(0xb5);
  std::ofstream(bad, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), bytes.size());
  const std::string latin1 = ErrorOf([&] { LoadHandMesh(bad); });
  EXPECT_NE(latin1.find(bad.string() + ": the glTF JSON does not parse"),
            std::string::npos)
      << latin1;
}

// Found by fuzz/glb_mesh_fuzzer.cc: assimp 5.2 allocates what a GLB
// header's lengths claim (4 GB for a 6 KB file).
TEST_F(MeshIoTest, GlbLengthsBeyondTheFileAreErrors) {
  const std::string good = ReadTextFile(Exported());
  auto error_with = [&](size_t at, uint32_t value) {
    std::string bytes = good;
    std::memcpy(bytes.data() + at, &value, 4);
    const fs::path bad = Path("lengths.glb");
    std::ofstream(bad, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), bytes.size());
    return ErrorOf([&] { LoadHandMesh(bad); });
  };
  const std::string where = Path("lengths.glb").string() + ": ";
  EXPECT_NE(error_with(8, 0xfffe8c19u).find(where + "GLB header claims"),
            std::string::npos);
  EXPECT_NE(error_with(12, 0xffffe8abu).find(where + "GLB's first chunk"),
            std::string::npos);
  uint32_t json_length = 0;
  std::memcpy(&json_length, good.data() + 12, 4);
  EXPECT_NE(error_with(20 + json_length, 0xfffffff0u)
                .find(where + "GLB's second chunk claims"),
            std::string::npos);
}

TEST_F(MeshIoTest, PositionFramesKeepJointPositionsOfFileFrames) {
  const HandModel file_frames = LoadHandMesh(Exported());
  RigMap rig = IdentityRigMap();
  rig.joint_frames = "positions";
  const HandModel rebuilt = ImportRiggedMesh(Exported(), rig);
  const Skeleton& a = file_frames.skeleton;
  const Skeleton& b = rebuilt.skeleton;
  for (int j = 0; j < a.NumJoints(); ++j) {
    EXPECT_EQ(a.RestPosition(j), b.RestPosition(j)) << a.joints[j].name;
  }
  // Same rest pose: the skins agree at rest.
  const Eigen::VectorXd rest = PoseLayout::Hand().RestPose();
  EXPECT_LT(
      (Skin(file_frames, rest) - Skin(rebuilt, rest)).cwiseAbs().maxCoeff(),
      1e-6f);
  const auto ra = ForwardKinematics(a, PoseLayout::Hand(), rest);
  const auto rb = ForwardKinematics(b, PoseLayout::Hand(), rest);
  EXPECT_LT(
      (KeypointPositions(ra) - KeypointPositions(rb)).cwiseAbs().maxCoeff(),
      1e-9);
  // The procedural digits are straight, so bone axes agree. The palm's y
  // points at the middle MCP (a few degrees off the model's y), which turns
  // the finger frames by about as much.
  const int wrist = FindJoint("wrist");
  const double palm_angle =
      Eigen::AngleAxisd(a.model_from_joint_rest[wrist].linear().transpose() *
                        b.model_from_joint_rest[wrist].linear())
          .angle();
  EXPECT_LT(palm_angle, 10.0 * M_PI / 180.0);
  for (int j = 0; j < a.NumJoints(); ++j) {
    const JointDef& def = a.joints[j];
    const Eigen::Matrix3d ra_j = a.model_from_joint_rest[j].linear();
    const Eigen::Matrix3d rb_j = b.model_from_joint_rest[j].linear();
    if (def.digit < 0) continue;
    EXPECT_GT(ra_j.col(1).dot(rb_j.col(1)), 1.0 - 1e-9) << def.name;
    if (def.digit > 0) {
      EXPECT_LT(Eigen::AngleAxisd(ra_j.transpose() * rb_j).angle(),
                10.0 * M_PI / 180.0)
          << def.name;
    }
  }

  // The thumb: rolled about its bone by thumb_roll_deg from the palm x made
  // orthogonal to the bone. Measure the procedural thumb's roll; with it the
  // rebuilt thumb frames equal the file's.
  const int cmc = FindJoint("thumb_cmc");
  const Eigen::Vector3d bone = a.model_from_joint_rest[cmc].linear().col(1);
  const Eigen::Vector3d palm_x = b.model_from_joint_rest[wrist].linear().col(0);
  const Eigen::Vector3d x0 = (palm_x - palm_x.dot(bone) * bone).normalized();
  const Eigen::Vector3d x = a.model_from_joint_rest[cmc].linear().col(0);
  rig.thumb_roll_deg =
      std::atan2(x0.cross(x).dot(bone), x0.dot(x)) * 180.0 / M_PI;
  const Skeleton fitted = ImportRiggedMesh(Exported(), rig).skeleton;
  for (int j = 0; j < a.NumJoints(); ++j) {
    if (a.joints[j].digit != 0) continue;
    EXPECT_LT((fitted.model_from_joint_rest[j].linear() -
               a.model_from_joint_rest[j].linear())
                  .norm(),
              1e-6)
        << a.joints[j].name;
  }
}

TEST_F(MeshIoTest, ForeignFileWithoutLabelsDerivesThemFromTheSkin) {
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  const aiString skin("skin");
  scene->mMaterials[0]->AddProperty(&skin, AI_MATKEY_NAME);
  WriteScene(*scene, Path("foreign.glb"));
  const HandModel loaded = LoadHandMesh(Path("foreign.glb"));
  EXPECT_EQ(loaded.name, "foreign");
  const HandMesh& mesh = loaded.mesh;
  ASSERT_EQ(mesh.NumVertices(), model().mesh.NumVertices());
  int agree = 0;
  for (int v = 0; v < mesh.NumVertices(); ++v) {
    ASSERT_GT(mesh.vertex_labels[v], kLabelBackground);
    ASSERT_LT(mesh.vertex_labels[v], NumPartLabels());
    agree += mesh.vertex_labels[v] == model().mesh.vertex_labels[v];
  }
  EXPECT_GT(agree, 0.8 * mesh.NumVertices());
  EXPECT_LT(MaxSkinDifference(loaded, model()), 1e-5);
}

TEST_F(MeshIoTest, ColladaFileImportsToTheSameSkin) {
  // Collada's reader splits every face corner; the importer joins them.
  std::unique_ptr<aiScene> scene = ReadScene(Exported());
  ASSERT_TRUE(scene);
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene.get(), "collada", Path("hand.dae").string()),
            AI_SUCCESS)
      << exporter.GetErrorString();
  const HandModel loaded = LoadHandMesh(Path("hand.dae"));
  const HandMesh& original = model().mesh;
  ASSERT_EQ(loaded.mesh.NumVertices(), original.NumVertices());
  EXPECT_EQ(loaded.mesh.NumTriangles(), original.NumTriangles());
  EXPECT_LT(MaxJointDistance(loaded, model()), 1e-6);
  // Vertices come back in another order (and Collada's text rounds some
  // coordinates): match them to the nearest original rest vertex.
  const auto nearest = [&](const Eigen::Vector3f& p) {
    Eigen::Index best;
    const float d = (original.rest_vertices.colwise() - p)
                        .colwise()
                        .squaredNorm()
                        .minCoeff(&best);
    return std::make_pair(static_cast<int>(best), std::sqrt(d));
  };
  Rng rng(3);
  const Eigen::VectorXd theta = RandomPose(rng);
  const Eigen::Matrix3Xf skin_a = Skin(model(), theta);
  const Eigen::Matrix3Xf skin_b = Skin(loaded, theta);
  for (int v = 0; v < loaded.mesh.NumVertices(); ++v) {
    const Eigen::Vector3f p = loaded.mesh.rest_vertices.col(v);
    const auto [match, distance] = nearest(p);
    ASSERT_LT(distance, 1e-6f) << "vertex " << v;
    EXPECT_EQ(loaded.mesh.vertex_labels[v], original.vertex_labels[match]);
    EXPECT_LT((skin_b.col(v) - skin_a.col(match)).norm(), 1e-5);
  }
}

TEST(RigMapTest, ValidateNamesTheProblem) {
  EXPECT_EQ(IdentityRigMap().Validate(), "");
  EXPECT_EQ(IdentityRigMap().joint_frames, "file");
  RigMap rig = IdentityRigMap();
  rig.joint_to_node.erase("ring_dip");
  EXPECT_NE(rig.Validate().find("ring_dip"), std::string::npos);
  rig = IdentityRigMap();
  rig.joint_to_node["sixth_finger"] = "x";
  EXPECT_NE(rig.Validate().find("sixth_finger"), std::string::npos);
  rig = IdentityRigMap();
  rig.joint_to_node["ring_dip"] = "ring_pip";
  EXPECT_NE(rig.Validate().find("both map to node 'ring_pip'"),
            std::string::npos);
  rig = IdentityRigMap();
  rig.unit_scale = 0.0;
  EXPECT_NE(rig.Validate().find("unit_scale"), std::string::npos);
  rig = IdentityRigMap();
  rig.joint_frames = "bones";
  EXPECT_NE(rig.Validate().find("joint_frames"), std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ImportRiggedMesh("whatever.glb", rig);
            }).find("invalid rig map"),
            std::string::npos);
}

TEST_F(MeshIoTest, ExportRejectsWhatTheFileCannotHold) {
  HandModel unnamed = model();
  unnamed.name.clear();
  EXPECT_NE(ErrorOf([&] {
              ExportGlb(unnamed, Path("unnamed.glb"));
            }).find("model name is empty"),
            std::string::npos);
  HandModel relabelled = model();
  relabelled.mesh.triangle_labels[0] =
      relabelled.mesh.triangle_labels[0] == kLabelPalm ? kLabelForearm
                                                       : kLabelPalm;
  EXPECT_NE(ErrorOf([&] {
              ExportGlb(relabelled, Path("relabelled.glb"));
            }).find("triangle labels"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(Path("unnamed.glb")));
  EXPECT_FALSE(fs::exists(Path("relabelled.glb")));
}

}  // namespace
}  // namespace handtrack
