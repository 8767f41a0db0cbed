#include "handtrack/eval/label_accuracy.h"

#include <cmath>

namespace handtrack {

double LabelAccuracy(const LabelImage& truth, const LabelImage& inferred,
                     std::vector<double>* per_label) {
  long hit[kLastScoredLabel + 1] = {0}, total[kLastScoredLabel + 1] = {0};
  for (size_t p = 0; p < truth.size(); ++p) {
    const int l = truth.data()[p];
    if (l < kFirstScoredLabel || l > kLastScoredLabel) continue;
    ++total[l];
    hit[l] += inferred.data()[p] == l;
  }
  double sum = 0;
  int present = 0;
  per_label->assign(kLastScoredLabel - kFirstScoredLabel + 1, NAN);
  for (int l = kFirstScoredLabel; l <= kLastScoredLabel; ++l) {
    if (total[l] == 0) continue;
    const double a = double(hit[l]) / total[l];
    (*per_label)[l - kFirstScoredLabel] = a;
    sum += a;
    ++present;
  }
  return present > 0 ? sum / present : -1.0;
}

}  // namespace handtrack
