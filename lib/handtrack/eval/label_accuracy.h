#pragma once

#include <vector>

#include "handtrack/image/image.h"

namespace handtrack {

// FINGERPAINT labels scored (FingerpaintLabelNames() 2..7): palm and the
// five digits. The forearm is left out: the RoI keeps only a little of it,
// and the painted forearm runs out of the frame.
inline constexpr int kFirstScoredLabel = 2, kLastScoredLabel = 7;

// The paper's FINGERPAINT score (Fig. 10): per scored label present in
// `truth`, the share of its pixels that `inferred` (same size, FINGERPAINT
// labels) labels the same; `per_label` gets them for labels 2..7 (NaN for
// a label not present). Returns their mean, or -1 when none is present.
double LabelAccuracy(const LabelImage& truth, const LabelImage& inferred,
                     std::vector<double>* per_label);

}  // namespace handtrack
