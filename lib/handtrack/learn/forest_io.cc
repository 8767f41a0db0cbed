#include "handtrack/learn/forest_io.h"

#include <H5Cpp.h>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
namespace {

void StringAttribute(H5::H5Object& o, const std::string& name,
                     const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  o.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

void IntAttribute(H5::H5Object& o, const std::string& name, int value) {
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

}  // namespace

void WriteForestTables(const fs::path& path, const ForestTables& t) {
  H5::Exception::dontPrint();
  const int row = 3 + t.feature_width + t.stats_width;
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    try {
      H5::H5File file(tmp.string(), H5F_ACC_TRUNC);
      H5::Group root = file.openGroup("/");
      StringAttribute(root, "format", t.format);
      IntAttribute(root, "version", kForestVersion);
      StringAttribute(root, "handtrack_version", Version());
      StringAttribute(root, "feature_type", t.feature_type);
      StringAttribute(root, "stats_type", t.stats_type);
      IntAttribute(root, "feature_width", t.feature_width);
      IntAttribute(root, "stats_width", t.stats_width);
      IntAttribute(root, "num_trees", int(t.trees.size()));
      if (!t.groups.empty()) {
        const hsize_t n = t.groups.size();
        file.createDataSet("groups", H5::PredType::NATIVE_INT32,
                           H5::DataSpace(1, &n))
            .write(t.groups.data(), H5::PredType::NATIVE_INT32);
      }
      for (size_t k = 0; k < t.trees.size(); ++k) {
        const hsize_t dims[2] = {hsize_t(t.trees[k].size() / row),
                                 hsize_t(row)};
        H5::DSetCreatPropList props;
        const hsize_t chunk[2] = {
            std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 4096)),
            hsize_t(row)};
        props.setChunk(2, chunk);
        props.setDeflate(4);
        H5::DataSet d = file.createDataSet("tree_" + std::to_string(k),
                                           H5::PredType::NATIVE_DOUBLE,
                                           H5::DataSpace(2, dims), props);
        d.write(t.trees[k].data(), H5::PredType::NATIVE_DOUBLE);
      }
    } catch (const H5::Exception& e) {
      HT_THROW("cannot write forest ", path.string(), ": ", e.getDetailMsg());
    }
  });
}

ForestTables ReadForestTables(const fs::path& path, const std::string& format) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "forest file");
  ForestTables t;
  try {
    if (!H5::H5File::isHdf5(path.string())) HT_THROW("not an HDF5 file");
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    H5::Group root = file.openGroup("/");
    t.format = ReadString(root, "format");
    if (t.format != format)
      HT_THROW("format is ", t.format, ", expected ", format);
    const int version = ReadInt(root, "version");
    if (version != kForestVersion) {
      HT_THROW("unsupported ", format, " version ", version,
               " (this build reads version ", kForestVersion, ")");
    }
    t.feature_type = ReadString(root, "feature_type");
    t.stats_type = ReadString(root, "stats_type");
    t.feature_width = ReadInt(root, "feature_width");
    t.stats_width = ReadInt(root, "stats_width");
    const int trees = ReadInt(root, "num_trees");
    if (trees < 1 || t.feature_width < 0 || t.stats_width < 0) {
      HT_THROW("invalid forest header");
    }
    const hsize_t row = hsize_t(3 + t.feature_width + t.stats_width);
    for (int k = 0; k < trees; ++k) {
      const std::string name = "tree_" + std::to_string(k);
      if (!file.nameExists(name)) HT_THROW("missing dataset '", name, "'");
      H5::DataSet d = file.openDataSet(name);
      hsize_t dims[2] = {0, 0};
      if (d.getSpace().getSimpleExtentNdims() != 2)
        HT_THROW(name, " is not a table");
      d.getSpace().getSimpleExtentDims(dims);
      if (dims[1] != row || dims[0] == 0)
        HT_THROW(name, " has the wrong shape");
      std::vector<double> table(dims[0] * dims[1]);
      d.read(table.data(), H5::PredType::NATIVE_DOUBLE);
      t.trees.push_back(std::move(table));
    }
    if (file.nameExists("groups")) {
      H5::DataSet g = file.openDataSet("groups");
      hsize_t n = 0;
      g.getSpace().getSimpleExtentDims(&n);
      if (n != hsize_t(trees)) HT_THROW("groups has the wrong size");
      t.groups.resize(n);
      g.read(t.groups.data(), H5::PredType::NATIVE_INT32);
    }
  } catch (const Error& e) {
    HT_THROW("cannot read forest ", path.string(), ": ", e.what());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read forest ", path.string(), ": ", e.getDetailMsg(),
             " (truncated or damaged file?)");
  }
  return t;
}

}  // namespace handtrack
