#pragma once

// Size checks of the HDF5 readers (internal, header-only: include only from
// .cc files that link HDF5). A dataset's header may claim any extent: with
// chunked storage, chunks never written read back as fill values, so a
// file of a few kilobytes can claim terabytes. Readers check what a
// dataset claims against what it stores before allocating for it.

#include <H5Cpp.h>

#include <cstdint>
#include <string>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack::h5limits {

// Deflate expands by at most ~1032:1; shuffle keeps the size. What a
// dataset claims may exceed its stored bytes by this factor plus
// kSlackBytes (datasets too small to be worth compressing).
inline constexpr uint64_t kMaxExpansion = 1100;
inline constexpr uint64_t kSlackBytes = 1 << 20;

// The number of elements of `dims`; throws on overflow of 2^62.
inline uint64_t ElementCount(const std::vector<hsize_t>& dims) {
  uint64_t n = 1;
  for (hsize_t d : dims) {
    if (d != 0 && n > (uint64_t(1) << 62) / d) {
      HT_THROW("dataset extent overflows");
    }
    n *= d;
  }
  return n;
}

inline std::vector<hsize_t> Dims(const H5::DataSet& dataset) {
  const H5::DataSpace space = dataset.getSpace();
  std::vector<hsize_t> dims(space.getSimpleExtentNdims());
  space.getSimpleExtentDims(dims.data());
  return dims;
}

// Throws naming the dataset unless reading all of it as elements of
// `element_bytes` bytes is backed by its stored bytes (see kMaxExpansion).
inline void CheckStored(const H5::DataSet& dataset, const std::string& name,
                        size_t element_bytes) {
  const uint64_t n = ElementCount(Dims(dataset));
  const uint64_t stored = dataset.getStorageSize();
  if (n > ((uint64_t(1) << 62) / element_bytes) ||
      n * element_bytes > stored * kMaxExpansion + kSlackBytes) {
    HT_THROW("dataset '", name, "' claims ", n, " elements but stores only ",
             stored, " bytes (damaged file?)");
  }
}

}  // namespace handtrack::h5limits
