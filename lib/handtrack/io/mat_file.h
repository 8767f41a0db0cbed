#pragma once

#include <filesystem>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

namespace handtrack {

// MATLAB Level 5 MAT-files (MathWorks, "MAT-File Format"), e.g. the NYU hand
// dataset's joint_data.mat: v6 (uncompressed) and v7 (each variable in a
// zlib-compressed miCOMPRESSED element), little-endian only. v7.3 files are
// HDF5 and are refused. Numeric (real), char and cell arrays are read;
// struct, sparse, object, function and opaque variables are skipped.

// Caps checked before anything is allocated: numbers of elements of one
// array, and bytes of one decompressed miCOMPRESSED element.
inline constexpr long kMaxMatElements = 1L << 27;  // 1 GiB as double
inline constexpr long kMaxMatDecompressedBytes = 1L << 30;

// One MATLAB variable (or cell element).
struct MatVariable {
  enum class Kind { kNumeric, kChar, kCell };
  std::string name;  // empty for cell elements
  Kind kind = Kind::kNumeric;
  std::vector<long> dims;    // MATLAB dims, at least 2
  std::vector<double> data;  // kNumeric: column-major, converted to double
  // kChar: the characters as UTF-8, column-major as stored (a 1xN row is
  // the string). dims count UTF-16 code units, as in MATLAB.
  std::string text;
  std::vector<MatVariable> cells;  // kCell: column-major

  // Product of dims (0 when dims is empty).
  long numel() const;
  // Column-major element of a numeric array by MATLAB subscripts (0-based,
  // one per dimension); throws on a wrong kind, rank or bound.
  double at(std::initializer_list<long> index) const;
};

// Reads every supported variable of a Level 5 MAT-file, by name. Integer
// classes are converted to double (64-bit values beyond 2^53 round).
// Throws handtrack::Error naming the file and the problem: not found, not a
// Level 5 MAT-file (a v7.3 file is named as such), big-endian, truncated
// element, bad zlib stream, data length inconsistent with dims, complex
// data.
std::map<std::string, MatVariable> ReadMatFile(
    const std::filesystem::path& path);

// Reads only the variables `names` (others are not decoded); throws also
// when one is missing or of an unsupported class (struct, sparse, ...).
std::map<std::string, MatVariable> ReadMatFile(
    const std::filesystem::path& path, const std::vector<std::string>& names);

// Writes a v6 (uncompressed) Level 5 MAT-file atomically: numeric variables
// as mxDOUBLE/miDOUBLE, char as mxCHAR/miUTF8 (dims count UTF-16 code
// units, as in MATLAB), cells recursively (their elements' names are
// ignored). Throws when a name is not a MATLAB identifier or repeats, when
// dims have fewer than 2 entries or do not match the data or text, or when
// a variable exceeds 4 GiB.
void WriteMatFile(const std::filesystem::path& path,
                  const std::vector<MatVariable>& variables);

}  // namespace handtrack
