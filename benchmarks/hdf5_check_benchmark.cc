// What CheckHdf5File (util/hdf5_check.h) costs: the whole-file read in a
// child process that every HDF5 reader does first, against one plain read
// of the same data. The file is shaped like a training set: N RoIs of
// 64 x 64 float depth and uint8 labels, chunked (16 RoIs) and deflated,
// a disc of hand in front of a constant background with a little noise.
#include <benchmark/benchmark.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "handtrack/util/hdf5_check.h"

namespace {
namespace fs = std::filesystem;

constexpr hsize_t kSide = 64, kChunk = 16;

fs::path MakeFile(long n) {
  const fs::path path =
      fs::temp_directory_path() /
      ("handtrack_hdf5_check_bench_" + std::to_string(getpid()) + "_" +
       std::to_string(n) + ".h5");
  if (fs::exists(path)) return path;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f =
      H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[3] = {hsize_t(n), kSide, kSide},
                chunk[3] = {kChunk, kSide, kSide};
  const hid_t space = H5Screate_simple(3, dims, nullptr);
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(plist, 3, chunk);
  H5Pset_shuffle(plist);
  H5Pset_deflate(plist, 4);
  const hid_t depth = H5Dcreate2(f, "depth", H5T_IEEE_F32LE, space, H5P_DEFAULT,
                                 plist, H5P_DEFAULT);
  const hid_t labels = H5Dcreate2(f, "labels", H5T_STD_U8LE, space, H5P_DEFAULT,
                                  plist, H5P_DEFAULT);
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  std::vector<float> z(kSide * kSide);
  std::vector<uint8_t> l(kSide * kSide);
  const hsize_t one[3] = {1, kSide, kSide};
  const hid_t row = H5Screate_simple(3, one, nullptr);
  for (long i = 0; i < n; ++i) {
    for (hsize_t y = 0; y < kSide; ++y) {
      for (hsize_t x = 0; x < kSide; ++x) {
        const float r = std::hypot(float(x) - 32.0f, float(y) - 32.0f);
        const bool hand = r < 24.0f;
        z[y * kSide + x] = hand ? 0.5f + 0.001f * r + noise(rng) : 10.0f;
        l[y * kSide + x] = hand ? uint8_t(1 + (x * 7 + y) % 20) : 0;
      }
    }
    const hsize_t start[3] = {hsize_t(i), 0, 0};
    const hid_t file_space = H5Dget_space(depth);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, one,
                        nullptr);
    H5Dwrite(depth, H5T_NATIVE_FLOAT, row, file_space, H5P_DEFAULT, z.data());
    H5Dwrite(labels, H5T_NATIVE_UINT8, row, file_space, H5P_DEFAULT, l.data());
    H5Sclose(file_space);
  }
  for (hid_t id : {row, space}) H5Sclose(id);
  H5Dclose(depth);
  H5Dclose(labels);
  H5Pclose(plist);
  H5Fclose(f);
  return path;
}

// One plain read of both datasets, 1024 RoIs at a time (what a reader of
// the whole set does).
void PlainRead(const fs::path& path, long n) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::vector<float> z(1024 * kSide * kSide);
  std::vector<uint8_t> l(1024 * kSide * kSide);
  const hid_t depth = H5Dopen2(f, "depth", H5P_DEFAULT);
  const hid_t labels = H5Dopen2(f, "labels", H5P_DEFAULT);
  for (long i = 0; i < n; i += 1024) {
    const hsize_t start[3] = {hsize_t(i), 0, 0},
                  count[3] = {hsize_t(std::min(1024L, n - i)), kSide, kSide};
    const hid_t memory = H5Screate_simple(3, count, nullptr);
    for (hid_t d : {depth, labels}) {
      const hid_t space = H5Dget_space(d);
      H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count,
                          nullptr);
      if (d == depth) {
        H5Dread(d, H5T_NATIVE_FLOAT, memory, space, H5P_DEFAULT, z.data());
      } else {
        H5Dread(d, H5T_NATIVE_UINT8, memory, space, H5P_DEFAULT, l.data());
      }
      H5Sclose(space);
    }
    H5Sclose(memory);
  }
  H5Dclose(depth);
  H5Dclose(labels);
  H5Fclose(f);
}

void SetCounters(benchmark::State& state, const fs::path& path) {
  state.counters["MB_file"] = double(fs::file_size(path)) / 1e6;
  state.counters["RoIs/s"] =
      benchmark::Counter(double(state.range(0)) * double(state.iterations()),
                         benchmark::Counter::kIsRate);
}

void BM_PlainRead(benchmark::State& state) {
  const fs::path path = MakeFile(state.range(0));
  for (auto _ : state) PlainRead(path, state.range(0));
  SetCounters(state, path);
}

void BM_ReadWholeHdf5File(benchmark::State& state) {
  const fs::path path = MakeFile(state.range(0));
  for (auto _ : state) handtrack::ReadWholeHdf5File(path);
  SetCounters(state, path);
}

void BM_CheckHdf5File(benchmark::State& state) {
  const fs::path path = MakeFile(state.range(0));
  for (auto _ : state) handtrack::CheckHdf5File(path);
  SetCounters(state, path);
}

BENCHMARK(BM_PlainRead)->Arg(8192)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadWholeHdf5File)->Arg(8192)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CheckHdf5File)->Arg(8192)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    if (e.path().filename().string().rfind(
            "handtrack_hdf5_check_bench_" + std::to_string(getpid()) + "_",
            0) == 0) {
      fs::remove(e.path());
    }
  }
  return 0;
}
