#include "handtrack/util/hdf5_check.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const fs::path& path) {
  try {
    CheckHdf5File(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class Hdf5CheckTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("handtrack_hdf5_check_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  void TearDown() override {
    SetHdf5CheckTimeout(0);
    fs::remove_all(dir_);
  }

  // A file like ours: a group, attributes of each kind, a scalar dataset
  // and a chunked, deflated 3-D dataset of 20 MB (two slabs).
  fs::path WriteGoodFile(haddr_t* last_chunk = nullptr,
                         hsize_t* last_chunk_size = nullptr) {
    const fs::path path = dir_ / "good.h5";
    const hid_t f =
        H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t g =
        H5Gcreate2(f, "group", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t scalar = H5Screate(H5S_SCALAR);
    const int one = 1;
    hid_t a =
        H5Acreate2(g, "int", H5T_STD_I32LE, scalar, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, &one);
    H5Aclose(a);
    const hid_t vstr = H5Tcopy(H5T_C_S1);
    H5Tset_size(vstr, H5T_VARIABLE);
    const char* text = "a variable-length string";
    a = H5Acreate2(f, "text", vstr, scalar, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, vstr, &text);
    H5Aclose(a);
    const hid_t fstr = H5Tcopy(H5T_C_S1);
    H5Tset_size(fstr, 8);
    a = H5Acreate2(g, "fixed", fstr, scalar, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, fstr, "fixed!!");
    H5Aclose(a);
    const hsize_t four = 4;
    const hid_t vector = H5Screate_simple(1, &four, nullptr);
    const double values[4] = {1, 2, 3, 4};
    a = H5Acreate2(g, "doubles", H5T_IEEE_F64LE, vector, H5P_DEFAULT,
                   H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, values);
    H5Aclose(a);
    hid_t d = H5Dcreate2(g, "scalar", H5T_IEEE_F32LE, scalar, H5P_DEFAULT,
                         H5P_DEFAULT, H5P_DEFAULT);
    const float half = 0.5f;
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, &half);
    H5Dclose(d);
    const hsize_t dims[3] = {40, 512, 512}, chunk[3] = {1, 512, 512};
    const hid_t space = H5Screate_simple(3, dims, nullptr);
    const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(plist, 3, chunk);
    H5Pset_deflate(plist, 1);
    d = H5Dcreate2(f, "frames", H5T_STD_U16LE, space, H5P_DEFAULT, plist,
                   H5P_DEFAULT);
    std::vector<uint16_t> data(40 * 512 * 512);
    for (size_t i = 0; i < data.size(); ++i) data[i] = uint16_t(i * 7919);
    H5Dwrite(d, H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
    if (last_chunk) {
      const hsize_t offset[3] = {39, 0, 0};
      unsigned mask = 0;
      H5Dget_chunk_info_by_coord(d, offset, &mask, last_chunk, last_chunk_size);
    }
    H5Dclose(d);
    for (hid_t id : {space, scalar, vector}) H5Sclose(id);
    H5Pclose(plist);
    H5Tclose(vstr);
    H5Tclose(fstr);
    H5Gclose(g);
    H5Fclose(f);
    return path;
  }

  // The good file with the deflate stream of its last chunk overwritten.
  fs::path WriteDamagedFile() {
    haddr_t address = 0;
    hsize_t size = 0;
    const fs::path path = WriteGoodFile(&address, &size);
    EXPECT_GT(size, 16u);
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(std::streamoff(address + 2));
    const std::string junk(std::min<hsize_t>(size - 4, 64), '\x5a');
    file.write(junk.data(), std::streamsize(junk.size()));
    return path;
  }

  fs::path dir_;
};

TEST_F(Hdf5CheckTest, AGoodFilePasses) {
  const fs::path path = WriteGoodFile();
  EXPECT_EQ(ErrorOf(path), "");
  EXPECT_NO_THROW(ReadWholeHdf5File(path));
}

TEST_F(Hdf5CheckTest, ADamagedChunkInTheLastSlabIsFound) {
  const std::string e = ErrorOf(WriteDamagedFile());
  EXPECT_NE(e.find("cannot read dataset '/frames'"), std::string::npos) << e;
}

TEST_F(Hdf5CheckTest, NotHdf5AndTruncatedFilesAreErrors) {
  const fs::path text = dir_ / "text.h5";
  WriteTextFile(text, "hello");
  EXPECT_EQ(ErrorOf(text), "not an HDF5 file");
  const std::string bytes = ReadTextFile(WriteGoodFile());
  const fs::path truncated = dir_ / "truncated.h5";
  WriteTextFile(truncated, bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(ErrorOf(truncated), "");
}

// The files on which HDF5 1.10.8 itself crashes, loops or allocates
// gigabytes (found by fuzzing: fuzz/known/, docs/reliability.md): each is
// an error here, never the end of this process.
TEST_F(Hdf5CheckTest, FilesThatCrashHdf5AreErrors) {
  SetHdf5CheckTimeout(2);
  int files = 0;
  for (const auto& e :
       fs::directory_iterator(fs::path(HANDTRACK_SOURCE_DIR) / "fuzz/known")) {
    if (e.path().extension() != ".h5") continue;
    ++files;
    const std::string error = ErrorOf(e.path());
    EXPECT_NE(error, "") << e.path();
    std::cout << e.path().filename().string() << ": " << error << "\n";
  }
  EXPECT_GE(files, 5);
}

TEST_F(Hdf5CheckTest, OffSkipsTheRead) {
  const fs::path damaged = WriteDamagedFile();
  const fs::path text = dir_ / "text.h5";
  WriteTextFile(text, "hello");
  setenv("HANDTRACK_HDF5_CHECK", "off", 1);
  const std::string damaged_error = ErrorOf(damaged),
                    text_error = ErrorOf(text);
  unsetenv("HANDTRACK_HDF5_CHECK");
  EXPECT_EQ(damaged_error, "");
  EXPECT_EQ(text_error, "not an HDF5 file");
}

}  // namespace
}  // namespace handtrack
