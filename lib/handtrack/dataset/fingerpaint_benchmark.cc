#include "handtrack/dataset/fingerpaint_benchmark.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "handtrack/io/json_util.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kSequences[] = {"global", "poses", "combined"};

// Smooth 0..1 ramp with zero velocity at both ends.
double Ease(double t) { return t * t * (3.0 - 2.0 * t); }

// A keyframe: global rotation, wrist position and the joint angles.
struct Key {
  Eigen::Quaterniond rotation;
  Eigen::Vector3d translation;
  Eigen::VectorXd theta;  // full pose (joints used)
};

Key RandomKey(const GeneratorInputs& in, const FingerpaintOptions& o,
              const Skeleton& skeleton, bool move_global, bool move_fingers,
              const Key* base, Rng& rng) {
  Key k;
  // Palm toward the camera, fingers up: the base orientation.
  const Eigen::Quaterniond facing(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  if (move_global || !base) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    const double angle = rng.Uniform(0.0, move_global ? 1.4 : 0.3);
    k.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)) * facing;
    const double r = move_global ? 0.15 : 0.02;
    k.translation = Eigen::Vector3d(rng.Uniform(-r, r), rng.Uniform(-r, r),
                                    o.distance + rng.Uniform(-r, r));
  } else {
    k.rotation = base->rotation;
    k.translation = base->translation;
  }
  if (move_fingers || !base) {
    k.theta = PoseLayout::Hand().RestPose();
    const ProtoPose& proto =
        in.proto_poses[rng.UniformInt(int(in.proto_poses.size()))];
    SampleProtoPose(proto, skeleton, in.limits, rng, &k.theta);
  } else {
    k.theta = base->theta;
  }
  return k;
}

Eigen::VectorXd Interpolate(const Key& a, const Key& b, double t,
                            double jitter_deg, Rng& rng) {
  const double s = Ease(t);
  Eigen::VectorXd theta = a.theta + s * (b.theta - a.theta);
  PoseLayout::SetRotation(a.rotation.slerp(s, b.rotation).normalized(), &theta);
  theta.segment<3>(PoseLayout::kTranslation) =
      a.translation + s * (b.translation - a.translation);
  // A little tremor on the digit angles.
  const PoseLayout& layout = PoseLayout::Hand();
  for (size_t j = 0; j < HandJointDefs().size(); ++j) {
    const int offset = layout.JointOffset(int(j));
    if (offset < 0 || HandJointDefs()[j].digit < 0) continue;
    theta[offset + kDofFlexion] += rng.Normal(0.0, jitter_deg * M_PI / 180.0);
  }
  return theta;
}

}  // namespace

std::vector<Eigen::VectorXd> FingerpaintSequencePoses(
    const GeneratorInputs& in, const HandModel& model,
    const FingerpaintOptions& o, int sequence, uint64_t stream) {
  HT_CHECK(sequence >= 0 && sequence < 3, "fingerpaint sequence ", sequence,
           " is not 0 (global), 1 (poses) or 2 (combined)");
  const bool move_global = sequence != 1, move_fingers = sequence != 0;
  const int key_step =
      std::max(1, int(std::lround(o.keyframe_seconds * o.fps)));
  Rng rng(o.seed, stream);
  std::vector<Key> keys;
  const int num_keys = o.frames / key_step + 2;
  for (int k = 0; k < num_keys; ++k) {
    keys.push_back(RandomKey(in, o, model.skeleton, move_global, move_fingers,
                             k ? &keys[0] : nullptr, rng));
  }
  std::vector<Eigen::VectorXd> poses(o.frames);
  for (int f = 0; f < o.frames; ++f) {
    const int k = f / key_step;
    const double t = double(f % key_step) / key_step;
    poses[f] =
        Interpolate(keys[k], keys[k + 1], t, move_fingers ? 0.0 : 0.5, rng);
    in.limits.Clamp(model.layout(), &poses[f]);
  }
  return poses;
}

std::vector<DepthImage> RenderSequenceFrames(
    const GeneratorInputs& in, const HandModel& model,
    const std::vector<Eigen::VectorXd>& poses, uint64_t noise_seed,
    uint64_t stream) {
  auto renderer = CreateDepthRenderer(in.render);
  renderer->SetMesh(model.mesh);
  std::vector<DepthImage> frames;
  constexpr int kBatch = 32;
  for (size_t first = 0; first < poses.size(); first += kBatch) {
    const size_t n = std::min<size_t>(kBatch, poses.size() - first);
    PoseBatch batch;
    for (size_t i = 0; i < n; ++i) {
      batch.Append(SkinningMatrices(
          model.skeleton,
          ForwardKinematics(model.skeleton, model.layout(), poses[first + i])));
    }
    std::vector<DepthImage> depths;
    renderer->Render(RenderView::FullImage(in.camera), batch, &depths, nullptr);
    ParallelFor(0, long(n), in.render.num_threads, [&](long i, int) {
      ApplySensorNoise(in.noise, in.camera, in.render.background_depth,
                       noise_seed, (stream << 32) | uint64_t(first + i),
                       &depths[i]);
    });
    for (auto& d : depths) frames.push_back(std::move(d));
  }
  return frames;
}

int FingerpaintLabel(int part) {
  if (part == kLabelBackground || part == kLabelForearm || part == kLabelPalm) {
    return part;
  }
  return 3 + (part - kLabelFirstDigitSegment) / 3;
}

const std::vector<std::string>& FingerpaintLabelNames() {
  static const std::vector<std::string> names = {
      "background", "forearm", "palm", "thumb",
      "index",      "middle",  "ring", "little"};
  return names;
}

std::string FingerpaintOptions::Validate() const {
  if (frames < 2) return StrCat("frames must be >= 2, got ", frames);
  if (!(fps > 0) || !(keyframe_seconds > 0)) {
    return "fps and keyframe_seconds must be positive";
  }
  if (!(distance > 0)) return "distance must be positive";
  return "";
}

void BuildFingerpaintBenchmark(const GeneratorInputs& in,
                               const std::vector<FingerpaintSubject>& subjects,
                               const FingerpaintOptions& o, const fs::path& out,
                               const ProgressFn& progress, bool overwrite) {
  const std::string problem = o.Validate();
  HT_CHECK(problem.empty(), "fingerpaint benchmark: ", problem);
  HT_CHECK(!subjects.empty(), "fingerpaint benchmark: no subjects");
  HT_CHECK(!in.proto_poses.empty(), "fingerpaint benchmark: no proto-poses");
  const float z_bg = in.render.background_depth;
  const long total = long(subjects.size()) * 3 * o.frames;
  long done = 0;
  WriteDirectoryAtomically(out, overwrite, [&](const fs::path& tmp) {
    auto renderer = CreateDepthRenderer(in.render);
    const RenderView view = RenderView::FullImage(in.camera);
    for (size_t s = 0; s < subjects.size(); ++s) {
      const HandModel& model = subjects[s].model;
      renderer->SetMesh(model.mesh);
      for (int q = 0; q < 3; ++q) {
        const fs::path dir = tmp / subjects[s].name / kSequences[q];
        fs::create_directories(dir / "depth");
        fs::create_directories(dir / "labels");
        const uint64_t stream = s * 3 + q;
        const std::vector<Eigen::VectorXd> sequence =
            FingerpaintSequencePoses(in, model, o, q, stream);
        std::ofstream truth(dir / "ground_truth.jsonl");
        constexpr int kBatch = 32;
        for (int first = 0; first < o.frames; first += kBatch) {
          const int n = std::min(kBatch, o.frames - first);
          std::vector<Eigen::VectorXd> poses(n);
          PoseBatch batch;
          for (int i = 0; i < n; ++i) {
            poses[i] = sequence[first + i];
            batch.Append(SkinningMatrices(
                model.skeleton,
                ForwardKinematics(model.skeleton, model.layout(), poses[i])));
          }
          std::vector<DepthImage> depths;
          std::vector<LabelImage> labels;
          renderer->Render(view, batch, &depths, &labels);
          ParallelFor(0, n, in.render.num_threads, [&](long i, int) {
            const int f = first + int(i);
            ApplySensorNoise(in.noise, in.camera, z_bg, o.seed,
                             (stream << 32) | uint64_t(f), &depths[i]);
            for (uint8_t& l : labels[i].pixels()) {
              l = uint8_t(FingerpaintLabel(l));
            }
            // Painted labels exist only where the sensor sees the hand.
            for (size_t p = 0; p < labels[i].size(); ++p) {
              if (depths[i].data()[p] >= z_bg) labels[i].data()[p] = 0;
            }
            char name[32];
            std::snprintf(name, sizeof(name), "%06d.png", f);
            WriteDepthPng16(dir / "depth" / name, depths[i], z_bg);
            WriteLabelPng(dir / "labels" / name, labels[i]);
          });
          for (int i = 0; i < n; ++i) {
            const Eigen::Matrix3Xd joints = KeypointPositions(
                ForwardKinematics(model.skeleton, model.layout(), poses[i]));
            const json j_joints = PointsJson(joints);
            truth << json{{"frame", first + i},
                          {"time", (first + i) / o.fps},
                          {"pose", VectorJson(poses[i])},
                          {"joints", j_joints}}
                         .dump()
                  << "\n";
          }
          done += n;
          if (progress) progress(done, total);
        }
        truth.close();
        if (!truth)
          HT_THROW("cannot write ", (dir / "ground_truth.jsonl").string());
      }
      if (subjects[s].write_files) {
        subjects[s].write_files(tmp / subjects[s].name);
      }
    }
    json subject_names = json::array();
    for (const auto& s : subjects) subject_names.push_back(s.name);
    json manifest =
        BenchmarkManifest("fingerpaint", in.camera, in.noise.enabled);
    manifest.update(
        {{"seed", o.seed},
         {"subjects", subject_names},
         {"sequences", {"global", "poses", "combined"}},
         {"frames_per_sequence", o.frames},
         {"fps", o.fps},
         {"depth",
          "<subject>/<sequence>/depth/%06d.png (16-bit mm, 0 = no data)"},
         {"labels", "<subject>/<sequence>/labels/%06d.png (8-bit)"},
         {"ground_truth", "<subject>/<sequence>/ground_truth.jsonl"},
         {"label_names", FingerpaintLabelNames()}});
    WriteTextFile(tmp / "manifest.json", manifest.dump(2) + "\n");
  });
}

fs::path FingerpaintSequence::FramePath(const std::string& kind,
                                        int frame) const {
  char file[32];
  std::snprintf(file, sizeof(file), "%06d.png", frame);
  return dir / kind / file;
}

FingerpaintManifest ReadFingerpaintManifest(const fs::path& dir) {
  if (!fs::is_directory(dir)) HT_THROW(dir.string(), ": no such folder");
  FingerpaintManifest m;
  m.dir = dir;
  m.manifest = dir / "manifest.json";
  const nlohmann::json j = ReadJson(m.manifest);
  try {
    if (!j.is_object() || j.value("format", "") != "handtrack.benchmark" ||
        j.value("kind", "") != "fingerpaint") {
      HT_THROW(
          "not a FINGERPAINT benchmark (format handtrack.benchmark, kind "
          "fingerpaint)");
    }
    m.camera = CameraFromJson(j.at("camera"), m.manifest);
    m.subjects = j.at("subjects").get<std::vector<std::string>>();
    m.frames_per_sequence = int(IntegerFromJson(
        j.at("frames_per_sequence"), "frames_per_sequence", 0, 1 << 30));
    m.sequences = j.at("sequences").get<std::vector<std::string>>();
  } catch (const std::exception& e) {
    HT_THROW(m.manifest.string(), ": ", e.what());
  }
  return m;
}

std::vector<FingerpaintSequence> FingerpaintSequences(
    const FingerpaintManifest& manifest,
    const std::vector<std::string>& subjects, int frames) {
  std::vector<FingerpaintSequence> out;
  for (const auto& subject : subjects) {
    for (const auto& name : manifest.sequences) {
      FingerpaintSequence s{subject, name, manifest.dir / subject / name,
                            frames};
      for (int f = 0; f < s.frames; ++f) {
        for (const char* kind : {"depth", "labels"}) {
          if (!fs::exists(s.FramePath(kind, f))) {
            HT_THROW("frame file ", s.FramePath(kind, f).string(),
                     " is missing");
          }
        }
      }
      out.push_back(s);
    }
  }
  return out;
}

std::vector<Eigen::Matrix3Xd> ReadFingerpaintTruth(
    const FingerpaintSequence& seq) {
  const fs::path path = seq.dir / "ground_truth.jsonl";
  std::ifstream in(path);
  if (!in) HT_THROW(path.string(), ": cannot open");
  std::vector<Eigen::Matrix3Xd> out;
  std::string line;
  long line_number = 0;
  const size_t keypoints = KeypointJoints().size();
  while (int(out.size()) < seq.frames && std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      const long frame = IntegerFromJson(j.at("frame"), "frame", 0, 1L << 40);
      if (frame != long(out.size())) {
        HT_THROW("frame ", frame, " where frame ", out.size(), " was due");
      }
      out.push_back(PointsFromJson(j.at("joints"), "joints"));
      if (size_t(out.back().cols()) != keypoints) {
        HT_THROW(out.back().cols(), " joints, expected ", keypoints);
      }
    } catch (const std::exception& e) {
      HT_THROW(path.string(), ":", line_number, ": ", e.what());
    }
  }
  if (int(out.size()) < seq.frames) {
    HT_THROW(path.string(), ": ", out.size(), " frames, expected ", seq.frames);
  }
  return out;
}

}  // namespace handtrack
