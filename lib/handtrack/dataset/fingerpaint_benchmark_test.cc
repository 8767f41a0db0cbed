#include "handtrack/dataset/fingerpaint_benchmark.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<json> Lines(const fs::path& path) {
  std::vector<json> lines;
  std::stringstream in(ReadTextFile(path));
  std::string line;
  while (std::getline(in, line)) lines.push_back(json::parse(line));
  return lines;
}

TEST(Fingerpaint, LabelsMergeDigitSegments) {
  EXPECT_EQ(FingerpaintLabel(kLabelBackground), 0);
  EXPECT_EQ(FingerpaintLabel(kLabelForearm), 1);
  EXPECT_EQ(FingerpaintLabel(kLabelPalm), 2);
  EXPECT_EQ(FingerpaintLabel(kLabelFirstDigitSegment + 2), 3);   // thumb tip
  EXPECT_EQ(FingerpaintLabel(kLabelFirstDigitSegment + 14), 7);  // little
  EXPECT_EQ(FingerpaintLabelNames().size(), 8u);
}

TEST(Fingerpaint, WritesSmoothLabelledSequences) {
  const fs::path out = fs::temp_directory_path() / "handtrack_fingerpaint_test";
  fs::remove_all(out);
  const GeneratorInputs in = TestGeneratorInputs(0, true);
  FingerpaintOptions o;
  o.frames = 12;
  std::vector<FingerpaintSubject> subjects = {{"a", CoarseTestHand(), nullptr},
                                              {"b", CoarseTestHand(), nullptr}};
  BuildFingerpaintBenchmark(in, subjects, o, out);
  const json manifest = json::parse(ReadTextFile(out / "manifest.json"));
  EXPECT_EQ(manifest["kind"], "fingerpaint");
  EXPECT_EQ(manifest["subjects"].size(), 2u);
  const FingerpaintManifest read = ReadFingerpaintManifest(out);
  EXPECT_EQ(read.subjects, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(read.frames_per_sequence, 12);
  const auto sequences = FingerpaintSequences(read, {"b"}, 5);
  ASSERT_EQ(sequences.size(), 3u);
  EXPECT_EQ(sequences[0].FramePath("labels", 4),
            out / "b" / sequences[0].name / "labels" / "000004.png");
  EXPECT_THROW(ReadFingerpaintManifest(out / "a"), Error);
  const PoseLayout& layout = PoseLayout::Hand();
  const int flex = layout.JointOffset(FindJoint("index_pip")) + kDofFlexion;
  for (const char* subject : {"a", "b"}) {
    for (const char* sequence : {"global", "poses", "combined"}) {
      const fs::path dir = out / subject / sequence;
      const auto truth = Lines(dir / "ground_truth.jsonl");
      ASSERT_EQ(truth.size(), 12u) << dir;
      double max_step = 0, max_flex_change = 0, max_shift = 0;
      for (size_t f = 0; f < truth.size(); ++f) {
        char name[32];
        std::snprintf(name, sizeof(name), "%06zu.png", f);
        const DepthImage depth = ReadDepthPng16(dir / "depth" / name, 10.0f);
        const LabelImage labels = ReadLabelPng(dir / "labels" / name);
        long hand = 0;
        for (size_t p = 0; p < labels.size(); ++p) {
          ASSERT_LE(labels.data()[p], 7);
          if (labels.data()[p] > 0) {
            ASSERT_LT(depth.data()[p], 10.0f);
          }
          hand += labels.data()[p] >= 2;
        }
        EXPECT_GT(hand, 100);
        if (f == 0) continue;
        const auto& a = truth[f - 1]["joints"];
        const auto& b = truth[f]["joints"];
        for (int k = 0; k < 21; ++k) {
          double d = 0;
          for (int c = 0; c < 3; ++c) {
            d += std::pow(a[k][c].get<double>() - b[k][c].get<double>(), 2);
          }
          max_step = std::max(max_step, std::sqrt(d));
        }
        const auto pa = truth[f - 1]["pose"].get<std::vector<double>>();
        const auto pb = truth[f]["pose"].get<std::vector<double>>();
        max_flex_change =
            std::max(max_flex_change, std::abs(pa[flex] - pb[flex]));
        max_shift = std::max(max_shift,
                             std::abs(pa[3] - pb[3]) + std::abs(pa[5] - pb[5]));
      }
      // Smooth at 30 fps: no joint moves over 3 cm between frames.
      EXPECT_LT(max_step, 0.03) << dir;
      if (std::string(sequence) == "global") {
        EXPECT_LT(max_flex_change, 0.05);  // fingers still but for tremor
      }
      if (std::string(sequence) == "poses") {
        EXPECT_LT(max_shift, 1e-9);  // the hand stays put
      }
    }
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace handtrack
