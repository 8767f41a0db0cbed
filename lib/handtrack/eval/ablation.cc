#include "handtrack/eval/ablation.h"

#include "handtrack/util/error.h"

namespace handtrack {

std::vector<TrackerVariant> AblationVariants(const std::string& ablate,
                                             bool quick,
                                             const TrackerOptions& base) {
  std::vector<TrackerVariant> out;
  if (ablate == "none") {
    out.push_back({"full", base});
  } else if (ablate == "particles") {
    const std::vector<int> sizes = quick
                                       ? std::vector<int>{10, 50}
                                       : std::vector<int>{10, 25, 50, 100, 200};
    for (bool reinit : {true, false}) {
      for (int p : sizes) {
        TrackerVariant v{StrCat(p, reinit ? "_reinit" : "_no_reinit"), base};
        v.options.fitter.pso.particles = p;
        v.options.use_reinitializer = reinit;
        out.push_back(v);
      }
    }
  } else if (ablate == "optimizer") {
    TrackerVariant v{"full", base};
    out.push_back(v);
    v.name = "no_splice";
    v.options.fitter.splice_share = 0.0;
    out.push_back(v);
    v.name = "no_splice_no_ages";
    v.options.fitter.pso.use_ages = false;
    out.push_back(v);
    v.name = "no_splice_no_ages_no_rerandomize";
    v.options.fitter.rerandomize = false;
    out.push_back(v);
    // Not in the paper: the full fitter with the other refinements.
    for (Refinement refine :
         {Refinement::kNone, Refinement::kLm, Refinement::kIcp}) {
      if (refine == base.fitter.refine) continue;
      TrackerVariant r{refine == Refinement::kNone
                           ? std::string("no_refine")
                           : "refine_" + RefinementName(refine),
                       base};
      r.options.fitter.refine = refine;
      out.push_back(r);
    }
  } else if (ablate == "reinit") {
    out.push_back({"full", base});
    for (int part = 0; part < 4; ++part) {
      TrackerVariant v{"", base};
      ReinitAblation& a = v.options.reinit_ablation;
      (part == 0   ? a.random_bins
       : part == 1 ? a.random_rotation
       : part == 2 ? a.random_translation
                   : a.random_proto_pose) = true;
      v.name = "random_" + a.Name();
      out.push_back(v);
    }
    TrackerVariant none{"no_reinit", base};
    none.options.use_reinitializer = false;
    out.push_back(none);
  } else if (ablate == "convergence") {
    TrackerVariant v{"full", base};
    v.options.fitter.pso.record_positions = true;
    out.push_back(v);
  } else {
    HT_THROW(
        "--ablate must be none, reinit, particles, optimizer or convergence, "
        "not '",
        ablate, "'");
  }
  return out;
}

}  // namespace handtrack
