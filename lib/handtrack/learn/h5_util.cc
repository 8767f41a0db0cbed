#include "handtrack/learn/h5_util.h"

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/h5_limits.h"
#include "handtrack/util/h5_untimed.h"
#include "handtrack/util/version.h"

namespace handtrack::h5 {
using H5::PredType;

void WriteMemoryFile(const std::filesystem::path& path, const std::string& what,
                     const std::function<void(H5::H5File& file)>& fill) {
  static std::atomic<long> counter{0};
  H5::Exception::dontPrint();
  std::vector<char> image;
  try {
    H5::FileAccPropList access;
    access.setCore(1 << 20, false);
    // A name of its own: the core driver never opens it.
    H5::H5File file(StrCat(path.string(), ".memory", counter++), H5F_ACC_TRUNC,
                    UntimedFileProps(), access);
    fill(file);
    file.flush(H5F_SCOPE_GLOBAL);
    const ssize_t size = H5Fget_file_image(file.getId(), nullptr, 0);
    if (size < 0) HT_THROW("cannot write ", what, ": H5Fget_file_image failed");
    image.resize(size_t(size));
    if (H5Fget_file_image(file.getId(), image.data(), image.size()) != size) {
      HT_THROW("cannot write ", what, ": H5Fget_file_image failed");
    }
    file.close();
  } catch (const H5::Exception& e) {
    HT_THROW("cannot write ", what, ": ", e.getDetailMsg());
  }
  WriteWholeFile(path, std::string(image.data(), image.size()), what);
}

void WriteString(H5::H5Object& o, const std::string& name,
                 const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  o.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

void WriteInt(H5::H5Object& o, const std::string& name, int value) {
  o.createAttribute(name, H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_INT32, &value);
}

std::string ReadString(const H5::H5Object& o, const std::string& name) {
  if (!o.attrExists(name)) HT_THROW("missing attribute '", name, "'");
  H5::Attribute a = o.openAttribute(name);
  std::string value;
  a.read(a.getStrType(), value);
  return value;
}

int ReadInt(const H5::H5Object& o, const std::string& name) {
  if (!o.attrExists(name)) HT_THROW("missing attribute '", name, "'");
  int value = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_INT32, &value);
  return value;
}

void WriteDouble(H5::H5Object& o, const std::string& name, double value) {
  o.createAttribute(name, H5::PredType::NATIVE_DOUBLE,
                    H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_DOUBLE, &value);
}

double ReadDouble(const H5::H5Object& o, const std::string& name) {
  if (!o.attrExists(name)) HT_THROW("missing attribute '", name, "'");
  double value = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_DOUBLE, &value);
  return value;
}

template <typename T>
void WriteVector(H5::Group& g, const std::string& name,
                 const H5::PredType& memory_type, const std::vector<T>& v,
                 const H5::PredType& file_type) {
  const hsize_t n = v.size();
  H5::DSetCreatPropList props;
  if (n > 0) {
    const hsize_t chunk = std::min<hsize_t>(n, 1 << 16);
    props.setChunk(1, &chunk);
    props.setShuffle();
    props.setDeflate(4);
  }
  g.createDataSet(name, file_type, H5::DataSpace(1, &n), Untimed(props))
      .write(v.data(), memory_type);
}

template <typename T>
std::vector<T> ReadVector(const H5::Group& g, const std::string& name,
                          const H5::PredType& memory_type, long expected) {
  if (!g.nameExists(name)) HT_THROW("missing dataset '", name, "'");
  H5::DataSet d = g.openDataSet(name);
  if (d.getSpace().getSimpleExtentNdims() != 1) HT_THROW(name, " is not 1-D");
  hsize_t n = 0;
  d.getSpace().getSimpleExtentDims(&n);
  if (expected >= 0 && n != hsize_t(expected)) {
    HT_THROW(name, " has ", n, " entries, expected ", expected);
  }
  h5limits::CheckStored(d, name, sizeof(T));
  std::vector<T> v(n);
  if (n > 0) d.read(v.data(), memory_type);
  return v;
}

template void WriteVector(H5::Group&, const std::string&, const H5::PredType&,
                          const std::vector<int32_t>&, const H5::PredType&);
template void WriteVector(H5::Group&, const std::string&, const H5::PredType&,
                          const std::vector<int16_t>&, const H5::PredType&);
template void WriteVector(H5::Group&, const std::string&, const H5::PredType&,
                          const std::vector<float>&, const H5::PredType&);
template void WriteVector(H5::Group&, const std::string&, const H5::PredType&,
                          const std::vector<double>&, const H5::PredType&);
template std::vector<int32_t> ReadVector(const H5::Group&, const std::string&,
                                         const H5::PredType&, long);
template std::vector<int16_t> ReadVector(const H5::Group&, const std::string&,
                                         const H5::PredType&, long);
template std::vector<float> ReadVector(const H5::Group&, const std::string&,
                                       const H5::PredType&, long);
template std::vector<double> ReadVector(const H5::Group&, const std::string&,
                                        const H5::PredType&, long);

void WriteForestTables(H5::Group& g, const ForestTables& t) {
  const int row = 3 + t.feature_width + t.stats_width;
  WriteString(g, "format", t.format);
  WriteInt(g, "version", kForestVersion);
  WriteString(g, "handtrack_version", Version());
  WriteString(g, "feature_type", t.feature_type);
  WriteString(g, "stats_type", t.stats_type);
  WriteInt(g, "feature_width", t.feature_width);
  WriteInt(g, "stats_width", t.stats_width);
  WriteInt(g, "num_trees", int(t.trees.size()));
  WriteString(g, "precision", t.single_precision ? "float32" : "float64");
  if (!t.groups.empty()) {
    const hsize_t n = t.groups.size();
    g.createDataSet("groups", H5::PredType::NATIVE_INT32, H5::DataSpace(1, &n),
                    UntimedDatasetProps())
        .write(t.groups.data(), H5::PredType::NATIVE_INT32);
  }
  // All node tables in one dataset (a jungle has a table per level; one
  // dataset each would cost more in HDF5 overhead than the nodes).
  std::vector<int32_t> rows;
  std::vector<double> nodes;
  for (const auto& table : t.trees) {
    rows.push_back(int32_t(table.size() / row));
    nodes.insert(nodes.end(), table.begin(), table.end());
  }
  WriteVector(g, "table_rows", PredType::NATIVE_INT32, rows,
              PredType::STD_I32LE);
  const hsize_t dims[2] = {hsize_t(nodes.size() / row), hsize_t(row)};
  H5::DSetCreatPropList props;
  const hsize_t chunk[2] = {
      std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 8192)), hsize_t(row)};
  props.setChunk(2, chunk);
  props.setShuffle();
  props.setDeflate(4);
  g.createDataSet(
       "nodes",
       t.single_precision ? PredType::IEEE_F32LE : PredType::IEEE_F64LE,
       H5::DataSpace(2, dims), Untimed(props))
      .write(nodes.data(), PredType::NATIVE_DOUBLE);
}

ForestTables ReadForestTables(const H5::Group& g, const std::string& format) {
  ForestTables t;
  t.format = ReadString(g, "format");
  if (t.format != format)
    HT_THROW("format is ", t.format, ", expected ", format);
  const int version = ReadInt(g, "version");
  if (version != kForestVersion) {
    HT_THROW("unsupported ", format, " version ", version,
             " (this build reads version ", kForestVersion, ")");
  }
  t.feature_type = ReadString(g, "feature_type");
  t.stats_type = ReadString(g, "stats_type");
  t.feature_width = ReadInt(g, "feature_width");
  t.stats_width = ReadInt(g, "stats_width");
  t.single_precision =
      g.attrExists("precision") && ReadString(g, "precision") == "float32";
  const int trees = ReadInt(g, "num_trees");
  // Widths beyond kMaxRowWidth are no model of ours (a histogram of that
  // many classes); the bound keeps 3 + widths from overflowing.
  constexpr int kMaxRowWidth = 1 << 20;
  if (trees < 1 || t.feature_width < 0 || t.stats_width < 0 ||
      t.feature_width > kMaxRowWidth || t.stats_width > kMaxRowWidth) {
    HT_THROW("invalid forest header");
  }
  const hsize_t row = hsize_t(3 + t.feature_width + t.stats_width);
  const auto rows =
      ReadVector<int32_t>(g, "table_rows", PredType::NATIVE_INT32, trees);
  if (!g.nameExists("nodes")) HT_THROW("missing dataset 'nodes'");
  H5::DataSet d = g.openDataSet("nodes");
  hsize_t dims[2] = {0, 0};
  if (d.getSpace().getSimpleExtentNdims() != 2) {
    HT_THROW("nodes is not a table");
  }
  d.getSpace().getSimpleExtentDims(dims);
  hsize_t total = 0;
  for (int32_t r : rows) {
    if (r < 1) HT_THROW("table_rows holds an empty table");
    total += hsize_t(r);
  }
  if (dims[1] != row || dims[0] != total) {
    HT_THROW("nodes is ", dims[0], "x", dims[1], ", expected ", total, "x",
             row);
  }
  h5limits::CheckStored(d, "nodes", sizeof(double));
  std::vector<double> nodes(dims[0] * dims[1]);
  d.read(nodes.data(), PredType::NATIVE_DOUBLE);
  size_t at = 0;
  for (int32_t r : rows) {
    t.trees.emplace_back(nodes.begin() + at, nodes.begin() + at + r * row);
    at += size_t(r) * row;
  }
  if (g.nameExists("groups")) {
    t.groups =
        ReadVector<int32_t>(g, "groups", H5::PredType::NATIVE_INT32, trees);
  }
  return t;
}

}  // namespace handtrack::h5
