#include "handtrack/learn/forest_io.h"

#include <H5Cpp.h>

#include "handtrack/learn/h5_util.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/hdf5_check.h"

namespace handtrack {
namespace fs = std::filesystem;

void WriteForestTables(const fs::path& path, const ForestTables& t) {
  H5::Exception::dontPrint();
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    h5::WriteMemoryFile(tmp, "forest " + path.string(), [&](H5::H5File& file) {
      H5::Group root = file.openGroup("/");
      h5::WriteForestTables(root, t);
    });
  });
}

ForestTables ReadForestTables(const fs::path& path, const std::string& format) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "forest file");
  try {
    CheckHdf5File(path);
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    return h5::ReadForestTables(file.openGroup("/"), format);
  } catch (const Error& e) {
    HT_THROW("cannot read forest ", path.string(), ": ", e.what());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read forest ", path.string(), ": ", e.getDetailMsg(),
             " (truncated or damaged file?)");
  }
}

}  // namespace handtrack
