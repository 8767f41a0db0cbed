#include "handtrack/io/mat_file.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

// Hand-built MAT-file pieces (little-endian), independent of the writer.
std::string U32(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = char((v >> (8 * i)) & 0xFF);
  return s;
}
std::string F32(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return U32(u);
}
std::string Pad8(std::string s) {
  s.append((8 - s.size() % 8) % 8, '\0');
  return s;
}
// Full element: 8-byte tag, data, padding.
std::string Elem(uint32_t type, const std::string& data) {
  return Pad8(U32(type) + U32(uint32_t(data.size())) + data);
}
// Small data element: byte count in the upper 16 bits of the type word.
std::string Small(uint32_t type, const std::string& data) {
  std::string s = U32((uint32_t(data.size()) << 16) | type) + data;
  s.resize(8, '\0');
  return s;
}
std::string Matrix(const std::string& body) {
  return U32(14) + U32(uint32_t(body.size())) + body;
}
std::string Flags(uint32_t cls, uint32_t flags = 0) {
  return Elem(6, U32(cls | flags) + U32(0));
}
std::string Dims(const std::vector<int32_t>& dims) {
  std::string s;
  for (int32_t d : dims) s += U32(uint32_t(d));
  return Elem(5, s);
}
std::string Header(const std::string& text = "MATLAB 5.0 MAT-file, test",
                   uint16_t version = 0x0100, const char* endian = "IM") {
  std::string h = text;
  h.resize(116, ' ');
  h.append(8, '\0');
  h.push_back(char(version & 0xFF));
  h.push_back(char(version >> 8));
  h += endian;
  return h;
}
// miCOMPRESSED element (not padded) holding zlib compress() of `element`.
std::string Compressed(const std::string& element) {
  uLongf size = compressBound(element.size());
  std::string z(size, '\0');
  EXPECT_EQ(
      compress(reinterpret_cast<Bytef*>(z.data()), &size,
               reinterpret_cast<const Bytef*>(element.data()), element.size()),
      Z_OK);
  z.resize(size);
  return U32(15) + U32(uint32_t(z.size())) + z;
}

class MatFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_mat_file_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path WriteBytes(const std::string& name, const std::string& bytes) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  // Reading `path` throws an Error naming the path and containing `what`.
  void ExpectReadError(const fs::path& path, const std::string& what,
                       const std::vector<std::string>* names = nullptr) {
    try {
      if (names) {
        ReadMatFile(path, *names);
      } else {
        ReadMatFile(path);
      }
      FAIL() << "expected an error for " << path;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  }
  fs::path dir_;
};

MatVariable Text(const std::string& name, const std::string& text, long units) {
  MatVariable v;
  v.name = name;
  v.kind = MatVariable::Kind::kChar;
  v.dims = {1, units};
  v.text = text;
  return v;
}

TEST_F(MatFileTest, RoundTripsNumericCharAndCell) {
  MatVariable joints;
  joints.name = "joint_xyz";
  joints.dims = {3, 2, 36, 3};
  for (long i = 0; i < 3 * 2 * 36 * 3; ++i) joints.data.push_back(0.5 * i - 7);
  MatVariable names;
  names.name = "joint_names";
  names.kind = MatVariable::Kind::kCell;
  names.dims = {1, 3};
  names.cells = {Text("", "F1_KNU3_A", 9), Text("", "caf\xc3\xa9", 4),
                 Text("", "", 0)};
  names.cells[2].dims = {0, 0};
  const fs::path path = dir_ / "sub" / "joint_data.mat";
  WriteMatFile(path, {joints, Text("label", "NYU hand", 8), names});

  const auto vars = ReadMatFile(path);
  ASSERT_EQ(vars.size(), 3u);
  const MatVariable& xyz = vars.at("joint_xyz");
  EXPECT_EQ(xyz.kind, MatVariable::Kind::kNumeric);
  EXPECT_EQ(xyz.dims, (std::vector<long>{3, 2, 36, 3}));
  EXPECT_EQ(xyz.numel(), 648);
  EXPECT_EQ(xyz.data, joints.data);
  // Column-major: (k, f, j, c) is at k + 3 * (f + 2 * (j + 36 * c)).
  EXPECT_EQ(xyz.at({0, 0, 0, 0}), -7);
  EXPECT_EQ(xyz.at({1, 0, 0, 0}), 0.5 * 1 - 7);
  EXPECT_EQ(xyz.at({0, 1, 0, 0}), 0.5 * 3 - 7);
  EXPECT_EQ(xyz.at({2, 1, 5, 0}), 0.5 * (2 + 3 * (1 + 2 * 5)) - 7);
  EXPECT_EQ(xyz.at({1, 0, 35, 2}), 0.5 * (1 + 3 * (0 + 2 * (35 + 36 * 2))) - 7);
  EXPECT_EQ(xyz.at({2, 1, 35, 2}), 0.5 * 647 - 7);
  EXPECT_THROW(xyz.at({3, 0, 0, 0}), Error);
  EXPECT_THROW(xyz.at({0, 0, 0}), Error);

  const MatVariable& label = vars.at("label");
  EXPECT_EQ(label.kind, MatVariable::Kind::kChar);
  EXPECT_EQ(label.dims, (std::vector<long>{1, 8}));
  EXPECT_EQ(label.text, "NYU hand");
  EXPECT_THROW(label.at({0, 0}), Error);

  const MatVariable& cell = vars.at("joint_names");
  ASSERT_EQ(cell.kind, MatVariable::Kind::kCell);
  EXPECT_EQ(cell.dims, (std::vector<long>{1, 3}));
  ASSERT_EQ(cell.cells.size(), 3u);
  EXPECT_EQ(cell.cells[0].text, "F1_KNU3_A");
  EXPECT_EQ(cell.cells[0].name, "");
  EXPECT_EQ(cell.cells[1].text, "caf\xc3\xa9");
  EXPECT_EQ(cell.cells[1].dims, (std::vector<long>{1, 4}));
  EXPECT_EQ(cell.cells[2].kind, MatVariable::Kind::kChar);
  EXPECT_EQ(cell.cells[2].dims, (std::vector<long>{0, 0}));

  const auto some = ReadMatFile(path, {"label"});
  ASSERT_EQ(some.size(), 1u);
  EXPECT_EQ(some.at("label").text, "NYU hand");
}

TEST_F(MatFileTest, WriterRefusesBadVariables) {
  MatVariable v;
  v.name = "x";
  v.dims = {2, 2};
  v.data = {1, 2, 3};
  EXPECT_THROW(WriteMatFile(dir_ / "a.mat", {v}), Error);  // 3 values for 4
  v.data.push_back(4);
  v.name = "2x";
  EXPECT_THROW(WriteMatFile(dir_ / "a.mat", {v}), Error);
  v.name = "x";
  EXPECT_THROW(WriteMatFile(dir_ / "a.mat", {v, v}), Error);
  v.dims = {4};
  EXPECT_THROW(WriteMatFile(dir_ / "a.mat", {v}), Error);
  EXPECT_FALSE(fs::exists(dir_ / "a.mat"));
}

// A v7 file built by hand: compressed variables, small data elements, other
// storage types, a skipped struct and an empty cell element.
std::string HandBuiltV7File() {
  std::string floats;
  for (int i = 0; i < 6; ++i) floats += F32(1.5f * i - 2);
  const std::string pts =
      Matrix(Flags(7) + Dims({2, 3}) + Elem(1, "pts") + Elem(7, floats));
  // Name "ab" and the value 200 (miUINT8) as small data elements.
  const std::string ab =
      Matrix(Flags(6) + Dims({1, 1}) + Small(1, "ab") + Small(2, "\xc8"));
  const std::string st =
      Matrix(Flags(2) + Dims({1, 1}) + Elem(1, "st") + Small(5, U32(32)) +
             Elem(1, std::string("x") + std::string(31, '\0')) + Matrix(""));
  const std::string units = std::string("h\0i\0", 4);
  const std::string cell =
      Matrix(Flags(1) + Dims({2, 1}) + Elem(1, "c") + Matrix("") +
             Matrix(Flags(4) + Dims({1, 2}) + Elem(1, "") + Elem(4, units)));
  return Header() + Compressed(pts) + Compressed(ab) + Compressed(st) +
         Compressed(cell) +
         Matrix(Flags(4) + Dims({1, 5}) + Elem(1, "s") + Elem(16, "hello"));
}

TEST_F(MatFileTest, ReadsHandBuiltCompressedFile) {
  const fs::path path = WriteBytes("v7.mat", HandBuiltV7File());
  const auto vars = ReadMatFile(path);
  ASSERT_EQ(vars.size(), 4u);  // the struct is skipped
  EXPECT_EQ(vars.count("st"), 0u);

  const MatVariable& pts = vars.at("pts");
  EXPECT_EQ(pts.kind, MatVariable::Kind::kNumeric);
  EXPECT_EQ(pts.dims, (std::vector<long>{2, 3}));
  for (long c = 0; c < 3; ++c) {
    for (long r = 0; r < 2; ++r) {
      EXPECT_EQ(pts.at({r, c}), 1.5 * (r + 2 * c) - 2);
    }
  }
  const MatVariable& ab = vars.at("ab");
  EXPECT_EQ(ab.dims, (std::vector<long>{1, 1}));
  EXPECT_EQ(ab.at({0, 0}), 200);

  const MatVariable& cell = vars.at("c");
  ASSERT_EQ(cell.cells.size(), 2u);
  EXPECT_EQ(cell.cells[0].kind, MatVariable::Kind::kNumeric);
  EXPECT_EQ(cell.cells[0].numel(), 0);
  EXPECT_EQ(cell.cells[1].kind, MatVariable::Kind::kChar);
  EXPECT_EQ(cell.cells[1].text, "hi");
  EXPECT_EQ(vars.at("s").text, "hello");

  const std::vector<std::string> st = {"st"};
  ExpectReadError(path, "struct", &st);
  const std::vector<std::string> missing = {"pts", "joint_uvd"};
  ExpectReadError(path, "joint_uvd", &missing);
}

TEST_F(MatFileTest, ErrorsNameTheFile) {
  ExpectReadError(dir_ / "missing.mat", "not found");
  ExpectReadError(WriteBytes("text.mat", std::string(200, 'x')),
                  "not a Level 5 MAT-file");
  ExpectReadError(WriteBytes("short.mat", "MATLAB"), "not a Level 5");

  // Cut a written file in the middle of its variable.
  MatVariable v;
  v.name = "joint_uvd";
  v.dims = {3, 100};
  v.data.assign(300, 1.25);
  const fs::path whole = dir_ / "whole.mat";
  WriteMatFile(whole, {v});
  const std::string bytes = ReadTextFile(whole);
  ExpectReadError(WriteBytes("cut.mat", bytes.substr(0, bytes.size() / 2)),
                  "truncated");
  ExpectReadError(WriteBytes("cut_tag.mat", bytes.substr(0, 132)), "truncated");

  // Corrupted zlib payload: header, 8-byte tag, then the stream.
  std::string z = HandBuiltV7File();
  for (size_t i = 128 + 8 + 4; i < 128 + 8 + 20; ++i) z[i] ^= 0x5A;
  ExpectReadError(WriteBytes("zlib.mat", z), "zlib");
  // The compressed element claims fewer bytes than the stream needs.
  std::string cut =
      Header() + Compressed(Matrix(Flags(6) + Dims({1, 1}) + Elem(1, "x") +
                                   Elem(9, std::string(8, '\0'))));
  const uint32_t n = uint32_t(cut.size() - 128 - 8);
  cut.replace(128 + 4, 4, U32(n - 3));
  ExpectReadError(WriteBytes("zlib_cut.mat", cut.substr(0, cut.size() - 3)),
                  "zlib");

  // v7.3: a MAT header in the HDF5 user block, version 0x0200.
  std::string v73 = Header(
      "MATLAB 7.3 MAT-file, Platform: GLNXA64, HDF5 schema 1.00 .", 0x0200);
  v73.resize(512, '\0');
  v73 += "\x89HDF\r\n\x1a\n";
  v73.append(64, '\0');
  ExpectReadError(WriteBytes("v73.mat", v73), "v7.3");
  ExpectReadError(WriteBytes("v73.mat", v73), "-v7");

  ExpectReadError(
      WriteBytes("big.mat", Header("MATLAB 5.0 MAT-file", 0x0001, "MI")),
      "big-endian");
  ExpectReadError(
      WriteBytes("complex.mat",
                 Header() + Matrix(Flags(6, 0x0800) + Dims({1, 1}) +
                                   Elem(1, "z") + Elem(9, std::string(8, 0)) +
                                   Elem(9, std::string(8, 0)))),
      "complex");
  ExpectReadError(
      WriteBytes("count.mat",
                 Header() + Matrix(Flags(6) + Dims({2, 2}) + Elem(1, "m") +
                                   Elem(9, std::string(24, 0)))),
      "need 4");
  // A subelement running past its matrix, though not past the file.
  std::string inner = Flags(6) + Dims({1, 1}) + Elem(1, "m");
  inner += U32(9) + U32(64);
  ExpectReadError(WriteBytes("enclosing.mat",
                             Header() + Matrix(inner) + std::string(128, 0)),
                  "enclosing matrix");
  // A hostile dims product.
  ExpectReadError(
      WriteBytes("huge.mat",
                 Header() + Matrix(Flags(6) + Dims({1 << 30, 1 << 30}) +
                                   Elem(1, "h") + Elem(9, std::string(8, 0)))),
      "elements");
}

}  // namespace
}  // namespace handtrack
