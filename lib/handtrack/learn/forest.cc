#include "handtrack/learn/forest.h"

namespace handtrack {

std::string ForestOptions::Validate() const {
  if (num_trees < 1) return "num_trees must be >= 1";
  if (max_depth < 0) return "max_depth must be >= 0";
  if (min_samples_split < 2) return "min_samples_split must be >= 2";
  if (candidate_features < 1 || candidate_thresholds < 1) {
    return "candidate_features and candidate_thresholds must be >= 1";
  }
  if (num_threads < 0) return "num_threads must be >= 0";
  return "";
}

}  // namespace handtrack
