#include "handtrack/util/hdf5_check.h"

#include <hdf5.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/h5_limits.h"
#include "handtrack/util/isolate.h"

namespace handtrack {
namespace {

namespace fs = std::filesystem;

// One read holds at most this much (bounded memory whatever a dataset's
// size); an attribute is read whole and may hold at most this much.
constexpr uint64_t kMaxSlabBytes = 16 << 20;
// More objects than any file of ours or of the datasets we read holds.
constexpr long kMaxObjects = 1 << 20;

std::atomic<double> check_timeout_s{0.0};

// Closes an HDF5 identifier at scope exit.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// The memory type to read `file_type` as, or -1 where HDF5 has none (our
// readers do not read such objects either).
hid_t MemoryType(hid_t file_type) {
  if (H5Tget_class(file_type) == H5T_STRING &&
      H5Tis_variable_str(file_type) > 0) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    if (t >= 0) H5Tset_size(t, H5T_VARIABLE);
    return t;
  }
  return H5Tget_native_type(file_type, H5T_DIR_ASCEND);
}

bool HasVariableLength(hid_t memory_type) {
  return H5Tis_variable_str(memory_type) > 0 ||
         H5Tdetect_class(memory_type, H5T_VLEN) > 0;
}

// The extent of `space`: {} for a scalar, nullopt-like (ok = false) for a
// null dataspace.
bool Extent(hid_t space, std::vector<hsize_t>* dims) {
  const H5S_class_t c = H5Sget_simple_extent_type(space);
  if (c == H5S_NULL) return false;
  if (c == H5S_SCALAR) {
    dims->clear();
    return true;
  }
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > H5S_MAX_RANK) HT_THROW("bad dataspace");
  dims->resize(size_t(rank));
  if (H5Sget_simple_extent_dims(space, dims->data(), nullptr) < 0) {
    HT_THROW("bad dataspace");
  }
  return true;
}

void ReadAttribute(hid_t object, const char* name, const std::string& where) {
  const std::string what = StrCat("attribute '", name, "' of '", where, "'");
  if (H5Aexists(object, name) <= 0) HT_THROW("cannot find ", what);
  const Id a(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) HT_THROW("cannot open ", what);
  const Id type(H5Aget_type(a.get()), H5Tclose);
  const Id space(H5Aget_space(a.get()), H5Sclose);
  if (!type.ok() || !space.ok()) HT_THROW("cannot read the type of ", what);
  std::vector<hsize_t> dims;
  if (!Extent(space.get(), &dims)) return;
  const Id memory(MemoryType(type.get()), H5Tclose);
  if (!memory.ok()) return;
  const size_t element = H5Tget_size(memory.get());
  const uint64_t n = h5limits::ElementCount(dims);
  if (element == 0 || n > kMaxSlabBytes / element) {
    HT_THROW(what, " claims ", n, " elements of ", element, " bytes");
  }
  std::vector<unsigned char> buffer(size_t(n) * element + 1, 0);
  if (n == 0) return;
  if (H5Aread(a.get(), memory.get(), buffer.data()) < 0) {
    HT_THROW("cannot read ", what);
  }
  if (HasVariableLength(memory.get())) {
    H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, buffer.data());
  }
}

struct Walk {
  std::string error;
  long objects = 0;
};

herr_t OnAttribute(hid_t object, const char* name, const H5A_info_t*,
                   void* data) {
  auto* where = static_cast<std::pair<Walk*, std::string>*>(data);
  try {
    ReadAttribute(object, name, where->second);
    return 0;
  } catch (const std::exception& e) {
    where->first->error = e.what();
    return -1;
  }
}

// Reads dataset `d` (named `name`) in slabs of at most kMaxSlabBytes.
void ReadDataset(hid_t d, const std::string& name) {
  const Id type(H5Dget_type(d), H5Tclose);
  const Id space(H5Dget_space(d), H5Sclose);
  if (!type.ok() || !space.ok()) {
    HT_THROW("cannot read the type of dataset '", name, "'");
  }
  std::vector<hsize_t> dims;
  if (!Extent(space.get(), &dims)) return;
  const uint64_t n = h5limits::ElementCount(dims);
  if (n == 0) return;
  // A header may claim any extent (docs/reliability.md): the readers refuse
  // what its stored bytes cannot back, and so does this.
  const uint64_t stored = H5Dget_storage_size(d);
  const size_t file_element = H5Tget_size(type.get());
  if (file_element == 0 || n > (uint64_t(1) << 62) / file_element ||
      n * file_element >
          stored * h5limits::kMaxExpansion + h5limits::kSlackBytes) {
    HT_THROW("dataset '", name, "' claims ", n, " elements but stores only ",
             stored, " bytes");
  }
  const Id memory(MemoryType(type.get()), H5Tclose);
  if (!memory.ok()) return;
  const size_t element = H5Tget_size(memory.get());
  if (element == 0 || element > kMaxSlabBytes) {
    HT_THROW("dataset '", name, "' has ", element, "-byte elements");
  }
  const bool vlen = HasVariableLength(memory.get());
  if (dims.empty()) {  // a scalar
    std::vector<unsigned char> one(element + 1, 0);
    if (H5Dread(d, memory.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, one.data()) <
        0) {
      HT_THROW("cannot read dataset '", name, "'");
    }
    if (vlen) {
      H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, one.data());
    }
    return;
  }
  const size_t rank = dims.size();
  // The slab: 1 along the leading dimensions, `block` along dimension k,
  // whole along the rest; k is the first dimension whose inner rows (the
  // bytes of one step along k) fit.
  size_t k = rank - 1;
  uint64_t inner = element;
  while (k > 0 && dims[k] <= kMaxSlabBytes / inner) {
    inner *= dims[k];
    --k;
  }
  const hsize_t block =
      std::max<hsize_t>(1, std::min<hsize_t>(dims[k], kMaxSlabBytes / inner));
  std::vector<hsize_t> start(rank, 0), count(rank, 1);
  for (size_t i = k + 1; i < rank; ++i) count[i] = dims[i];
  std::vector<unsigned char> buffer(size_t(block * inner) + 1, 0);
  const Id file_space(H5Scopy(space.get()), H5Sclose);
  for (;;) {
    count[k] = std::min<hsize_t>(block, dims[k] - start[k]);
    // The memory space has the slab's shape: HDF5's fast path for equal
    // shapes, not its element-wise one.
    const Id memory_space(H5Screate_simple(int(rank), count.data(), nullptr),
                          H5Sclose);
    if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(),
                            nullptr, count.data(), nullptr) < 0 ||
        !memory_space.ok()) {
      HT_THROW("cannot select in dataset '", name, "'");
    }
    std::fill(buffer.begin(), buffer.end(), 0);
    if (H5Dread(d, memory.get(), memory_space.get(), file_space.get(),
                H5P_DEFAULT, buffer.data()) < 0) {
      HT_THROW("cannot read dataset '", name, "'");
    }
    if (vlen) {
      H5Dvlen_reclaim(memory.get(), memory_space.get(), H5P_DEFAULT,
                      buffer.data());
    }
    // Next slab: along k, then carry into the leading dimensions.
    start[k] += count[k];
    size_t i = k;
    while (start[i] >= dims[i]) {
      if (i == 0) return;
      start[i] = 0;
      --i;
      ++start[i];
    }
  }
}

herr_t OnObject(hid_t root, const char* name, const H5O_info_t* info,
                void* data) {
  Walk& walk = *static_cast<Walk*>(data);
  try {
    if (++walk.objects > kMaxObjects) {
      HT_THROW("holds more than ", kMaxObjects, " objects");
    }
    const std::string where =
        std::strcmp(name, ".") == 0 ? "/" : StrCat("/", name);
    const Id object(H5Oopen(root, name, H5P_DEFAULT), H5Oclose);
    if (!object.ok()) HT_THROW("cannot open '", where, "'");
    std::pair<Walk*, std::string> context(&walk, where);
    hsize_t index = 0;
    if (H5Aiterate2(object.get(), H5_INDEX_NAME, H5_ITER_NATIVE, &index,
                    OnAttribute, &context) < 0) {
      if (walk.error.empty()) {
        walk.error = StrCat("cannot list the attributes of '", where, "'");
      }
      return -1;
    }
    if (info->type == H5O_TYPE_DATASET) ReadDataset(object.get(), where);
    return 0;
  } catch (const std::exception& e) {
    walk.error = e.what();
    return -1;
  }
}

// In the checking child: a damaged file can make HDF5 allocate what a
// string's length claims (gigabytes); with its address space capped at
// what it has plus kChildHeadroom that allocation fails, and HDF5 reports
// an error. Not under a sanitizer, whose shadow memory is itself
// terabytes of address space.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HANDTRACK_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define HANDTRACK_ASAN 1
#endif
void LimitChildMemory() {
#ifndef HANDTRACK_ASAN
  constexpr uint64_t kChildHeadroom = uint64_t(2) << 30;
  FILE* statm = std::fopen("/proc/self/statm", "r");
  if (!statm) return;
  unsigned long long pages = 0;
  const bool ok = std::fscanf(statm, "%llu", &pages) == 1;
  std::fclose(statm);
  if (!ok) return;
  const rlim_t limit =
      rlim_t(pages) * rlim_t(sysconf(_SC_PAGESIZE)) + rlim_t(kChildHeadroom);
  const rlimit r{limit, limit};
  setrlimit(RLIMIT_AS, &r);
#endif
}

}  // namespace

void ReadWholeHdf5File(const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) HT_THROW("not an HDF5 file");
  const Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) HT_THROW("HDF5 cannot open it");
  Walk walk;
  if (H5Ovisit2(file.get(), H5_INDEX_NAME, H5_ITER_NATIVE, OnObject, &walk,
                H5O_INFO_BASIC) < 0) {
    HT_THROW(walk.error.empty() ? "HDF5 cannot list its objects" : walk.error);
  }
}

void SetHdf5CheckTimeout(double seconds) { check_timeout_s = seconds; }

void CheckHdf5File(const fs::path& path) {
  const char* setting = std::getenv("HANDTRACK_HDF5_CHECK");
  if (setting && std::string(setting) == "off") {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    if (H5Fis_hdf5(path.c_str()) <= 0) HT_THROW("not an HDF5 file");
    return;
  }
  double timeout = check_timeout_s;
  if (timeout <= 0) {
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    timeout = 60.0 + (ec ? 0.0 : double(size) / 5e6);
  }
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) HT_THROW("not an HDF5 file");
  const IsolatedResult r = RunIsolated(
      [&] {
        LimitChildMemory();
        ReadWholeHdf5File(path);
      },
      timeout);
  switch (r.status) {
    case IsolatedResult::Status::kOk:
      return;
    case IsolatedResult::Status::kFailed:
      HT_THROW(r.message, " (truncated or damaged file?)");
    case IsolatedResult::Status::kCrashed:
      HT_THROW("the HDF5 library crashed reading it (", r.message,
               "): the file is damaged");
    case IsolatedResult::Status::kTimedOut:
      HT_THROW("the HDF5 library ", r.message,
               " reading it: the file is damaged (or set "
               "HANDTRACK_HDF5_CHECK=off for a file you trust)");
  }
}

}  // namespace handtrack
