#include "handtrack/eval/ablation.h"

#include <gtest/gtest.h>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

std::vector<std::string> Names(const std::vector<TrackerVariant>& v) {
  std::vector<std::string> out;
  for (const auto& x : v) out.push_back(x.name);
  return out;
}

TEST(AblationVariants, NamesAndSettings) {
  const TrackerOptions base;
  EXPECT_EQ(Names(AblationVariants("none", false, base)),
            std::vector<std::string>{"full"});
  const auto particles = AblationVariants("particles", true, base);
  EXPECT_EQ(Names(particles),
            (std::vector<std::string>{"10_reinit", "50_reinit", "10_no_reinit",
                                      "50_no_reinit"}));
  EXPECT_EQ(particles[1].options.fitter.pso.particles, 50);
  EXPECT_FALSE(particles[2].options.use_reinitializer);
  EXPECT_EQ(AblationVariants("particles", false, base).size(), 10u);
  const auto optimizer = AblationVariants("optimizer", false, base);
  ASSERT_EQ(optimizer.size(), 6u);
  EXPECT_EQ(optimizer[4].name, "refine_lm");
  EXPECT_EQ(optimizer[4].options.fitter.refine, Refinement::kLm);
  EXPECT_TRUE(optimizer[4].options.fitter.pso.use_ages);
  EXPECT_EQ(optimizer[5].name, "refine_icp");
  EXPECT_EQ(optimizer[5].options.fitter.refine, Refinement::kIcp);
  TrackerOptions refining;
  refining.fitter.refine = Refinement::kLm;
  const auto without = AblationVariants("optimizer", false, refining);
  ASSERT_EQ(without.size(), 6u);
  EXPECT_EQ(without[4].name, "no_refine");
  EXPECT_EQ(without[4].options.fitter.refine, Refinement::kNone);
  EXPECT_EQ(without[5].name, "refine_icp");
  EXPECT_EQ(optimizer[1].options.fitter.splice_share, 0.0);
  EXPECT_FALSE(optimizer[3].options.fitter.pso.use_ages);
  EXPECT_FALSE(optimizer[3].options.fitter.rerandomize);
  EXPECT_EQ(Names(AblationVariants("reinit", false, base)),
            (std::vector<std::string>{"full", "random_L1", "random_R",
                                      "random_T", "random_P", "no_reinit"}));
  EXPECT_TRUE(AblationVariants("convergence", false, base)[0]
                  .options.fitter.pso.record_positions);
  EXPECT_THROW(AblationVariants("everything", false, base), Error);
}

}  // namespace
}  // namespace handtrack
