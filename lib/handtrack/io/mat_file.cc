#include "handtrack/io/mat_file.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <utility>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

// Data types of element tags (MAT-File Format, table 1-1).
enum : uint32_t {
  miINT8 = 1,
  miUINT8 = 2,
  miINT16 = 3,
  miUINT16 = 4,
  miINT32 = 5,
  miUINT32 = 6,
  miSINGLE = 7,
  miDOUBLE = 9,
  miINT64 = 12,
  miUINT64 = 13,
  miMATRIX = 14,
  miCOMPRESSED = 15,
  miUTF8 = 16,
  miUTF16 = 17,
  miUTF32 = 18,
};

// Array classes (low byte of the array flags).
enum : uint32_t {
  mxCELL = 1,
  mxSTRUCT = 2,
  mxOBJECT = 3,
  mxCHAR = 4,
  mxSPARSE = 5,
  mxDOUBLE = 6,
  mxSINGLE = 7,
  mxINT8 = 8,
  mxUINT64 = 15,
  mxFUNCTION = 16,
  mxOPAQUE = 17,
};

constexpr uint32_t kComplexFlag = 0x0800;
constexpr size_t kHeaderBytes = 128;
constexpr size_t kTextBytes = 116;
constexpr int kMaxCellDepth = 64;
constexpr char kHdf5Signature[] = "\x89HDF\r\n\x1a\n";

// Little-endian value at p.
template <typename T>
T Load(const char* p) {
  char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    std::reverse(b, b + sizeof(T));
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <typename T>
void Store(T v, std::string* out) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    std::reverse(b, b + sizeof(T));
  }
  out->append(b, sizeof(T));
}

// Bytes per value of a numeric storage type; 0 for others.
size_t StorageSize(uint32_t type) {
  switch (type) {
    case miINT8:
    case miUINT8:
      return 1;
    case miINT16:
    case miUINT16:
    case miUTF16:
      return 2;
    case miINT32:
    case miUINT32:
    case miSINGLE:
    case miUTF32:
      return 4;
    case miDOUBLE:
    case miINT64:
    case miUINT64:
      return 8;
    default:
      return 0;
  }
}

template <typename T>
void DecodeAs(const char* p, size_t count, double* out) {
  for (size_t i = 0; i < count; ++i) {
    out[i] = static_cast<double>(Load<T>(p + i * sizeof(T)));
  }
}

// Converts `count` values of storage `type` (StorageSize(type) > 0).
void DecodeNumbers(uint32_t type, const char* p, size_t count, double* out) {
  switch (type) {
    case miINT8:
      return DecodeAs<int8_t>(p, count, out);
    case miUINT8:
      return DecodeAs<uint8_t>(p, count, out);
    case miINT16:
      return DecodeAs<int16_t>(p, count, out);
    case miUINT16:
    case miUTF16:
      return DecodeAs<uint16_t>(p, count, out);
    case miINT32:
      return DecodeAs<int32_t>(p, count, out);
    case miUINT32:
    case miUTF32:
      return DecodeAs<uint32_t>(p, count, out);
    case miSINGLE:
      return DecodeAs<float>(p, count, out);
    case miDOUBLE:
      return DecodeAs<double>(p, count, out);
    case miINT64:
      return DecodeAs<int64_t>(p, count, out);
    case miUINT64:
      return DecodeAs<uint64_t>(p, count, out);
  }
}

std::string ClassName(uint32_t cls) {
  switch (cls) {
    case mxCELL:
      return "cell";
    case mxSTRUCT:
      return "struct";
    case mxOBJECT:
      return "object";
    case mxCHAR:
      return "char";
    case mxSPARSE:
      return "sparse";
    case mxFUNCTION:
      return "function handle";
    case mxOPAQUE:
      return "opaque (MATLAB class object)";
    default:
      if (cls >= mxDOUBLE && cls <= mxUINT64) return "numeric";
      return StrCat("unknown class ", cls);
  }
}

std::string DimsString(const std::vector<long>& dims) {
  std::string s;
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) s += 'x';
    s += std::to_string(dims[i]);
  }
  return s;
}

void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) cp = 0xFFFD;
  if (cp < 0x80) {
    out->push_back(char(cp));
  } else if (cp < 0x800) {
    out->push_back(char(0xC0 | (cp >> 6)));
    out->push_back(char(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(char(0xE0 | (cp >> 12)));
    out->push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(char(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(char(0xF0 | (cp >> 18)));
    out->push_back(char(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(char(0x80 | (cp & 0x3F)));
  }
}

// UTF-8 to UTF-16 code units; false when `s` is not valid UTF-8.
bool Utf8ToUtf16(const std::string& s, std::vector<uint16_t>* out) {
  out->clear();
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, cp = c & 0x07;
    } else {
      return false;
    }
    if (i + size_t(extra) >= s.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    static constexpr uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      return false;
    }
    if (cp >= 0x10000) {
      cp -= 0x10000;
      out->push_back(uint16_t(0xD800 | (cp >> 10)));
      out->push_back(uint16_t(0xDC00 | (cp & 0x3FF)));
    } else {
      out->push_back(uint16_t(cp));
    }
    i += size_t(extra) + 1;
  }
  return true;
}

bool IsMatlabName(const std::string& name) {
  if (name.empty() || name.size() > 63) return false;
  const auto alpha = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
  };
  if (!alpha(name[0])) return false;
  return std::all_of(name.begin(), name.end(), [&](char c) {
    return alpha(c) || (c >= '0' && c <= '9') || c == '_';
  });
}

// ---------------------------------------------------------------- reading

struct Span {
  const char* data = nullptr;
  size_t size = 0;
  const char* what = "";  // for messages: "the file", ...
};

struct Element {
  uint32_t type = 0;
  Span body;
};

// Array flags, dims and name of a miMATRIX element.
struct MatrixHeader {
  uint32_t cls = 0;
  uint32_t flags = 0;
  std::vector<long> dims;
  long numel = 0;  // saturates above kMaxMatElements
  std::string name;
  size_t pos = 0;  // offset of the next subelement
};

// A class the reader skips; becomes an Error if the variable was requested.
struct Unsupported {
  std::string what;
};

class Parser {
 public:
  explicit Parser(std::string path) : path_(std::move(path)) {}

  template <typename... Args>
  [[noreturn]] void Fail(const Args&... args) const {
    HT_THROW(path_, ": ", StrCat(args...), Where());
  }

  // Location of later messages: the top-level element and its variable.
  void SetElement(size_t offset, bool compressed) {
    element_offset_ = offset;
    compressed_ = compressed;
    var_.clear();
  }
  void SetVariable(const std::string& name) { var_ = name; }

  // A little-endian Level 4 file starts with the int32 type code MOPT
  // (O*100 + P*10 + T, T <= 2), then rows, columns and imagf (0 or 1).
  static bool LooksLevel4(const std::string& bytes) {
    if (bytes.size() < 20) return false;
    const uint32_t mopt = Load<uint32_t>(bytes.data());
    const uint32_t imagf = Load<uint32_t>(bytes.data() + 12);
    return mopt < 5000 && mopt % 10 <= 2 && imagf <= 1;
  }

  void CheckHeader(const std::string& bytes) const {
    const bool hdf5_at_0 = bytes.compare(0, 8, kHdf5Signature) == 0;
    const bool hdf5_at_512 =
        bytes.size() >= 520 && bytes.compare(512, 8, kHdf5Signature) == 0;
    const bool v73_text = bytes.compare(0, 10, "MATLAB 7.3") == 0;
    const uint16_t version =
        bytes.size() >= kHeaderBytes ? Load<uint16_t>(bytes.data() + 124) : 0;
    if (hdf5_at_0 || hdf5_at_512 || v73_text ||
        (version == 0x0200 && bytes.compare(126, 2, "IM") == 0)) {
      Fail(
          "a MATLAB v7.3 MAT-file (HDF5-based), which is not supported; save "
          "it in MATLAB with save(..., '-v7') or read it as HDF5");
    }
    if (bytes.size() < kHeaderBytes) {
      Fail("not a Level 5 MAT-file: ", bytes.size(),
           " bytes, shorter than the 128-byte header",
           LooksLevel4(bytes) ? " (it looks like a Level 4 MAT-file, which is "
                                "not supported: save it with -v6 or -v7)"
                              : "");
    }
    const std::string endian = bytes.substr(126, 2);
    if (endian == "MI") {
      Fail(
          "a big-endian MAT-file (endian indicator \"MI\"), which is not "
          "supported; save it again on a little-endian machine");
    }
    if (endian != "IM") {
      Fail(
          "not a Level 5 MAT-file (no \"IM\" endian indicator at byte 126 of "
          "the header)",
          LooksLevel4(bytes) ? "; it looks like a Level 4 MAT-file, which is "
                               "not supported: save it with -v6 or -v7"
                             : "");
    }
    if (version != 0x0100) {
      Fail("unsupported MAT-file version 0x", std::hex, version,
           " (expected 0x0100)");
    }
  }

  // Reads the element at *pos of `in` and moves *pos past it and its
  // padding (miCOMPRESSED elements are not padded).
  Element ReadElement(const Span& in, size_t* pos, const char* what) const {
    const size_t left = in.size - *pos;
    if (left < 8) {
      Fail("truncated MAT-file: ", what, " needs an 8-byte tag but ", in.what,
           " has ", left, " bytes left");
    }
    const char* tag = in.data + *pos;
    const uint32_t word = Load<uint32_t>(tag);
    if (word >> 16) {  // small data element: 4-byte tag, data in the next 4
      const uint32_t bytes = word >> 16;
      if (bytes > 4) {
        Fail("bad small data element (", what, "): ", bytes,
             " bytes, at most 4 fit");
      }
      *pos += 8;
      return {word & 0xFFFF, {tag + 4, bytes, "the enclosing matrix"}};
    }
    const uint32_t bytes = Load<uint32_t>(tag + 4);
    if (bytes > left - 8) {
      Fail("truncated MAT-file: ", what, " claims ", bytes, " bytes but ",
           in.what, " has ", left - 8, " left");
    }
    size_t next = *pos + 8 + bytes;
    if (word != miCOMPRESSED) {
      // Tolerates a missing pad at the very end.
      next += std::min<size_t>((8 - bytes % 8) % 8, in.size - next);
    }
    *pos = next;
    return {word, {tag + 8, bytes, "the enclosing matrix"}};
  }

  std::string Inflate(const Span& in) const {
    z_stream zs{};
    if (inflateInit(&zs) != Z_OK) Fail("cannot initialise zlib");
    struct End {
      z_stream* zs;
      ~End() { inflateEnd(zs); }
    } end{&zs};
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data));
    zs.avail_in = static_cast<uInt>(in.size);
    const auto cap = static_cast<size_t>(kMaxMatDecompressedBytes);
    std::string out(std::min(cap, std::max<size_t>(4 * in.size, 4096)), '\0');
    while (true) {
      if (zs.total_out == out.size()) {
        if (out.size() >= cap) {
          Fail("compressed variable decompresses to more than ", cap, " bytes");
        }
        out.resize(std::min(cap, 2 * out.size()));
      }
      zs.next_out = reinterpret_cast<Bytef*>(out.data() + zs.total_out);
      zs.avail_out = static_cast<uInt>(out.size() - zs.total_out);
      const int ret = inflate(&zs, Z_NO_FLUSH);
      if (ret == Z_STREAM_END) break;
      if (ret == Z_BUF_ERROR && zs.avail_in == 0) {
        Fail("bad zlib stream: the compressed data ends before the stream");
      }
      if (ret != Z_OK && ret != Z_BUF_ERROR) {
        Fail("bad zlib stream: ", zs.msg ? zs.msg : "error", " (zlib code ",
             ret, ")");
      }
    }
    out.resize(zs.total_out);
    return out;
  }

  MatrixHeader ReadHeader(const Span& m) const {
    MatrixHeader h;
    const Element flags = ReadElement(m, &h.pos, "array flags");
    if (flags.type != miUINT32 || flags.body.size < 4) {
      Fail("array flags have data type ", flags.type, " and ", flags.body.size,
           " bytes, expected miUINT32 (6) and 8");
    }
    h.flags = Load<uint32_t>(flags.body.data);
    h.cls = h.flags & 0xFF;
    if (h.cls == mxOPAQUE) return h;  // no dims or name follow
    const Element dims = ReadElement(m, &h.pos, "dimensions");
    if ((dims.type != miINT32 && dims.type != miUINT32) ||
        dims.body.size % 4 != 0 || dims.body.size < 8) {
      Fail("dimensions have data type ", dims.type, " and ", dims.body.size,
           " bytes, expected miINT32 (5) and at least 2 values");
    }
    h.numel = 1;
    for (size_t i = 0; i < dims.body.size / 4; ++i) {
      const long d = Load<int32_t>(dims.body.data + 4 * i);
      if (d < 0) Fail("negative dimension ", d);
      h.dims.push_back(d);
      h.numel = d > 0 && h.numel > kMaxMatElements / d
                    ? kMaxMatElements + 1
                    : std::min(h.numel * d, kMaxMatElements + 1);
    }
    const Element name = ReadElement(m, &h.pos, "array name");
    if (name.type != miINT8 && name.type != miUINT8 && name.type != miUTF8) {
      Fail("array name has data type ", name.type, ", expected miINT8 (1)");
    }
    h.name.assign(name.body.data, name.body.size);
    while (!h.name.empty() && h.name.back() == '\0') h.name.pop_back();
    return h;
  }

  static bool Supported(uint32_t cls) {
    return cls == mxCELL || cls == mxCHAR ||
           (cls >= mxDOUBLE && cls <= mxUINT64);
  }

  // Contents of an unnamed (cell element) miMATRIX.
  MatVariable ReadMatrix(const Span& m, int depth) const {
    if (depth > kMaxCellDepth) {
      Fail("cell arrays nested deeper than ", kMaxCellDepth);
    }
    if (m.size == 0) {  // MATLAB's empty cell element
      MatVariable v;
      v.dims = {0, 0};
      return v;
    }
    const MatrixHeader h = ReadHeader(m);
    if (!Supported(h.cls)) throw Unsupported{ClassName(h.cls) + " array"};
    return ReadBody(h, m, depth);
  }

  MatVariable ReadBody(const MatrixHeader& h, const Span& m, int depth) const {
    if (h.flags & kComplexFlag) {
      Fail("complex data, which is not supported");
    }
    if (h.numel > kMaxMatElements) {
      Fail("dims ", DimsString(h.dims), " have more than ", kMaxMatElements,
           " elements");
    }
    MatVariable v;
    v.dims = h.dims;
    size_t pos = h.pos;
    if (h.cls == mxCELL) {
      v.kind = MatVariable::Kind::kCell;
      if (static_cast<size_t>(h.numel) > (m.size - pos) / 8) {
        Fail("cell array of ", h.numel, " elements does not fit in the ",
             m.size - pos, " bytes left");
      }
      v.cells.reserve(size_t(h.numel));
      for (long i = 0; i < h.numel; ++i) {
        const Element e = ReadElement(m, &pos, "cell element");
        if (e.type != miMATRIX) {
          Fail("cell element ", i, " has data type ", e.type,
               ", expected miMATRIX (14)");
        }
        v.cells.push_back(ReadMatrix(e.body, depth + 1));
      }
      return v;
    }
    const Element d = ReadElement(m, &pos, "array data");
    if (h.cls == mxCHAR) {
      v.kind = MatVariable::Kind::kChar;
      ReadChars(d, h, &v.text);
      return v;
    }
    const size_t size = StorageSize(d.type);
    if (size == 0 || d.type == miUTF16 || d.type == miUTF32) {
      Fail("numeric data has data type ", d.type, ", not a numeric type");
    }
    if (d.body.size % size != 0) {
      Fail("numeric data of ", d.body.size, " bytes is not a whole number of ",
           size, "-byte values");
    }
    CheckCount(d.body.size / size, h);
    v.data.resize(size_t(h.numel));
    DecodeNumbers(d.type, d.body.data, v.data.size(), v.data.data());
    return v;
  }

  void CheckCount(size_t count, const MatrixHeader& h) const {
    if (count != static_cast<size_t>(h.numel)) {
      Fail("the data holds ", count, " values but dims ", DimsString(h.dims),
           " need ", h.numel);
    }
  }

  // Char data as UTF-8; dims count UTF-16 code units.
  void ReadChars(const Element& d, const MatrixHeader& h,
                 std::string* text) const {
    if (d.type == miUTF8) {
      text->assign(d.body.data, d.body.size);
      std::vector<uint16_t> units;
      if (!Utf8ToUtf16(*text, &units)) {
        Fail("character data is not valid UTF-8");
      }
      CheckCount(units.size(), h);
      return;
    }
    const size_t size = StorageSize(d.type);
    if (size == 0 || d.type == miSINGLE || d.type == miDOUBLE) {
      Fail("character data has data type ", d.type,
           ", expected miUTF8 (16) or an integer type");
    }
    if (d.body.size % size != 0) {
      Fail("character data of ", d.body.size,
           " bytes is not a whole number of ", size, "-byte values");
    }
    const size_t count = d.body.size / size;
    CheckCount(count, h);
    std::vector<double> units(count);
    DecodeNumbers(d.type, d.body.data, count, units.data());
    text->clear();
    text->reserve(count);
    for (size_t i = 0; i < count; ++i) {
      const double u = units[i];
      uint32_t cp = u >= 0 && u <= 0x10FFFF ? uint32_t(u) : 0xFFFD;
      if (cp >= 0xD800 && cp <= 0xDBFF && i + 1 < count &&
          units[i + 1] >= 0xDC00 && units[i + 1] <= 0xDFFF) {
        cp = 0x10000 + ((cp - 0xD800) << 10) + (uint32_t(units[++i]) - 0xDC00);
      }
      AppendUtf8(cp, text);
    }
  }

 private:
  std::string Where() const {
    if (element_offset_ == std::string::npos) return "";
    std::string s = " (";
    if (!var_.empty()) s += "variable '" + var_ + "', ";
    s += compressed_ ? "compressed element at byte " : "element at byte ";
    s += std::to_string(element_offset_) + ")";
    return s;
  }

  std::string path_;
  size_t element_offset_ = std::string::npos;
  bool compressed_ = false;
  std::string var_;
};

std::string ReadBytes(const fs::path& path) {
  CheckFileExists(path, "MAT-file");
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) HT_THROW("cannot read MAT-file ", path.string(), ": ", ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) HT_THROW("cannot open MAT-file ", path.string());
  std::string bytes(size, '\0');
  in.read(bytes.data(), std::streamsize(size));
  if (!in || in.gcount() != std::streamsize(size)) {
    HT_THROW("cannot read MAT-file ", path.string());
  }
  return bytes;
}

std::map<std::string, MatVariable> Read(const fs::path& path,
                                        const std::vector<std::string>* names) {
  const std::string bytes = ReadBytes(path);
  Parser parser(path.string());
  parser.CheckHeader(bytes);
  // Subsystem data (all zeros or all spaces: none) is skipped.
  const std::string sub = bytes.substr(kTextBytes, 8);
  const uint64_t subsystem =
      sub == std::string(8, '\0') || sub == std::string(8, ' ')
          ? 0
          : Load<uint64_t>(sub.data());
  const std::set<std::string> wanted =
      names ? std::set<std::string>(names->begin(), names->end())
            : std::set<std::string>();
  const Span file{bytes.data(), bytes.size(), "the file"};
  std::map<std::string, MatVariable> vars;
  std::vector<std::string> seen;
  size_t pos = kHeaderBytes;
  while (pos < file.size) {
    if (file.size - pos < 8 &&
        std::all_of(bytes.begin() + long(pos), bytes.end(),
                    [](char c) { return c == '\0'; })) {
      break;  // trailing padding
    }
    const size_t at = pos;
    parser.SetElement(at, false);
    const Element e = parser.ReadElement(file, &pos, "data element");
    if (at == subsystem) continue;
    std::string inflated;
    Span m;
    if (e.type == miCOMPRESSED) {
      parser.SetElement(at, true);
      inflated = parser.Inflate(e.body);
      const Span in{inflated.data(), inflated.size(),
                    "the decompressed element"};
      size_t inner_pos = 0;
      const Element inner =
          parser.ReadElement(in, &inner_pos, "compressed variable");
      if (inner.type != miMATRIX) {
        parser.Fail("compressed element holds data type ", inner.type,
                    ", expected miMATRIX (14)");
      }
      m = inner.body;
    } else if (e.type == miMATRIX) {
      m = e.body;
    } else {
      parser.Fail("data element of type ", e.type,
                  ", expected miMATRIX (14) or miCOMPRESSED (15)");
    }
    if (m.size == 0) continue;
    const MatrixHeader h = parser.ReadHeader(m);
    if (h.name.empty()) continue;  // e.g. MATLAB's subsystem data
    parser.SetVariable(h.name);
    seen.push_back(h.name);
    if (names && !wanted.count(h.name)) continue;
    MatVariable v;
    try {
      if (!parser.Supported(h.cls)) {
        throw Unsupported{ClassName(h.cls) + " array"};
      }
      v = parser.ReadBody(h, m, 0);
    } catch (const Unsupported& u) {
      if (names) parser.Fail("holds a ", u.what, ", which is not supported");
      continue;
    }
    v.name = h.name;
    if (vars.count(h.name)) parser.Fail("the variable appears twice");
    vars.emplace(h.name, std::move(v));
  }
  if (names) {
    for (const std::string& name : *names) {
      if (vars.count(name)) continue;
      std::string list;
      for (const std::string& s : seen) list += (list.empty() ? "" : ", ") + s;
      HT_THROW(path.string(), ": no variable '", name,
               "' (the file has: ", list.empty() ? "none" : list, ")");
    }
  }
  return vars;
}

// ---------------------------------------------------------------- writing

class Writer {
 public:
  explicit Writer(std::string path) : path_(std::move(path)) {
    std::string text = "MATLAB 5.0 MAT-file, written by handtrack";
    text.resize(kTextBytes, ' ');
    out_ = text;
    out_.append(8, '\0');  // no subsystem data
    Store<uint16_t>(0x0100, &out_);
    out_ += "IM";
  }

  void WriteVariable(const MatVariable& v, const std::string& name,
                     const std::string& where, int depth) {
    if (depth > kMaxCellDepth) {
      HT_THROW(path_, ": ", where, ": cells nested deeper than ",
               kMaxCellDepth);
    }
    if (v.dims.size() < 2) {
      HT_THROW(path_, ": ", where, ": dims need at least 2 entries, got ",
               v.dims.size());
    }
    long numel = 1;
    for (long d : v.dims) {
      if (d < 0 || d > std::numeric_limits<int32_t>::max()) {
        HT_THROW(path_, ": ", where, ": dimension ", d, " out of range");
      }
      if (d > 0 && numel > kMaxMatElements / d) {
        HT_THROW(path_, ": ", where, ": dims ", DimsString(v.dims),
                 " have more than ", kMaxMatElements, " elements");
      }
      numel *= d;
    }
    Store<uint32_t>(miMATRIX, &out_);
    const size_t size_at = out_.size();
    Store<uint32_t>(0, &out_);
    const size_t start = out_.size();

    uint32_t cls = mxDOUBLE;
    if (v.kind == MatVariable::Kind::kChar) cls = mxCHAR;
    if (v.kind == MatVariable::Kind::kCell) cls = mxCELL;
    std::string body;
    Store<uint32_t>(cls, &body);
    Store<uint32_t>(0, &body);
    Element(miUINT32, body);
    body.clear();
    for (long d : v.dims) Store<int32_t>(int32_t(d), &body);
    Element(miINT32, body);
    Element(miINT8, name);

    const auto check_count = [&](size_t count, const char* what) {
      if (count != static_cast<size_t>(numel)) {
        HT_THROW(path_, ": ", where, ": ", count, " ", what, " but dims ",
                 DimsString(v.dims), " need ", numel);
      }
    };
    switch (v.kind) {
      case MatVariable::Kind::kNumeric:
        check_count(v.data.size(), "values");
        body.clear();
        body.reserve(8 * v.data.size());
        for (double x : v.data) Store<double>(x, &body);
        Element(miDOUBLE, body);
        break;
      case MatVariable::Kind::kChar: {
        std::vector<uint16_t> units;
        if (!Utf8ToUtf16(v.text, &units)) {
          HT_THROW(path_, ": ", where, ": text is not valid UTF-8");
        }
        check_count(units.size(), "UTF-16 code units");
        // miUTF8 rather than miUINT16: scipy decodes the latter by its
        // uint16_codec, which mangles non-ASCII text by default.
        Element(miUTF8, v.text);
        break;
      }
      case MatVariable::Kind::kCell:
        check_count(v.cells.size(), "cells");
        for (size_t i = 0; i < v.cells.size(); ++i) {
          WriteVariable(v.cells[i], "", StrCat(where, " cell ", i), depth + 1);
        }
        break;
    }
    const size_t size = out_.size() - start;
    if (size > std::numeric_limits<uint32_t>::max()) {
      HT_THROW(path_, ": ", where,
               ": over 4 GiB, too large for a v6 MAT-file element");
    }
    std::string patch;
    Store<uint32_t>(uint32_t(size), &patch);
    out_.replace(size_at, 4, patch);
  }

  const std::string& bytes() const { return out_; }

 private:
  void Element(uint32_t type, const std::string& data) {
    if (data.size() > std::numeric_limits<uint32_t>::max()) {
      HT_THROW(path_, ": data over 4 GiB, too large for a v6 MAT-file");
    }
    Store<uint32_t>(type, &out_);
    Store<uint32_t>(uint32_t(data.size()), &out_);
    out_ += data;
    out_.append((8 - data.size() % 8) % 8, '\0');
  }

  std::string path_;
  std::string out_;
};

}  // namespace

long MatVariable::numel() const {
  if (dims.empty()) return 0;
  long n = 1;
  for (long d : dims) n *= d;
  return n;
}

double MatVariable::at(std::initializer_list<long> index) const {
  HT_CHECK(kind == Kind::kNumeric, "MAT variable '", name, "' is not numeric");
  HT_CHECK(index.size() == dims.size(), "MAT variable '", name, "' has ",
           dims.size(), " dims, got ", index.size(), " subscripts");
  HT_CHECK(static_cast<long>(data.size()) == numel(), "MAT variable '", name,
           "' holds ", data.size(), " values for dims ", DimsString(dims));
  long offset = 0;
  long stride = 1;
  size_t k = 0;
  for (long i : index) {
    HT_CHECK(i >= 0 && i < dims[k], "MAT variable '", name, "': subscript ", k,
             " is ", i, ", outside [0, ", dims[k], ")");
    offset += i * stride;
    stride *= dims[k];
    ++k;
  }
  return data[size_t(offset)];
}

std::map<std::string, MatVariable> ReadMatFile(const fs::path& path) {
  return Read(path, nullptr);
}

std::map<std::string, MatVariable> ReadMatFile(
    const fs::path& path, const std::vector<std::string>& names) {
  return Read(path, &names);
}

void WriteMatFile(const fs::path& path,
                  const std::vector<MatVariable>& variables) {
  Writer writer(path.string());
  std::set<std::string> names;
  for (const MatVariable& v : variables) {
    if (!IsMatlabName(v.name)) {
      HT_THROW(path.string(), ": variable name '", v.name,
               "' is not a MATLAB identifier (a letter, then letters, digits "
               "or '_', at most 63)");
    }
    if (!names.insert(v.name).second) {
      HT_THROW(path.string(), ": variable '", v.name, "' given twice");
    }
    writer.WriteVariable(v, v.name, "variable '" + v.name + "'", 0);
  }
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    WriteWholeFile(tmp, writer.bytes(), path.string());
  });
}

}  // namespace handtrack
