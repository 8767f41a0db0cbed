#pragma once

// HDF5 helpers shared by the model files of `learn` and `track` (internal:
// include only from .cc files that link HDF5).

#include <H5Cpp.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "handtrack/learn/forest_io.h"

namespace handtrack::h5 {

// Builds an HDF5 file in memory (the core driver, no backing store) with
// `fill`, then writes its bytes to `path` with checked writes and a close
// that reports errors. HDF5 itself never writes to disk, so a full disk is
// an exception naming `what`, never a failed H5Fclose in a destructor.
// Pass a temporary path (WriteFileAtomically).
void WriteMemoryFile(const std::filesystem::path& path, const std::string& what,
                     const std::function<void(H5::H5File& file)>& fill);

void WriteString(H5::H5Object& o, const std::string& name,
                 const std::string& value);
void WriteInt(H5::H5Object& o, const std::string& name, int value);
void WriteDouble(H5::H5Object& o, const std::string& name, double value);
// Throw Error on a missing attribute.
std::string ReadString(const H5::H5Object& o, const std::string& name);
int ReadInt(const H5::H5Object& o, const std::string& name);
double ReadDouble(const H5::H5Object& o, const std::string& name);

// 1-D datasets (chunked, deflated). Read throws unless it holds `expected`
// entries (any count if expected < 0).
template <typename T>
void WriteVector(H5::Group& g, const std::string& name,
                 const H5::PredType& memory_type, const std::vector<T>& v,
                 const H5::PredType& file_type);
template <typename T>
std::vector<T> ReadVector(const H5::Group& g, const std::string& name,
                          const H5::PredType& memory_type, long expected);

// Forest / jungle node tables inside a group (the group's attributes and
// datasets are those of a whole forest file, docs/formats.md).
void WriteForestTables(H5::Group& g, const ForestTables& tables);
ForestTables ReadForestTables(const H5::Group& g, const std::string& format);

}  // namespace handtrack::h5
