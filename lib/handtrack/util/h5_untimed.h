#pragma once

// HDF5 creation property lists without object times (internal,
// header-only: include only from .cc files that link HDF5). By default HDF5
// stores each object's modification time in its header, so the same data
// written a second later differs in bytes; our files must depend only on
// their inputs and seeds (docs/reliability.md).

#include <H5Cpp.h>

#include <string>

namespace handtrack::h5 {

// For H5File(..., H5F_ACC_TRUNC, UntimedFileProps()): the root group.
inline H5::FileCreatPropList UntimedFileProps() {
  H5::FileCreatPropList p;
  H5Pset_obj_track_times(p.getId(), false);
  return p;
}

// For createDataSet; `props` keeps its other settings (chunks, filters).
inline H5::DSetCreatPropList Untimed(H5::DSetCreatPropList props) {
  H5Pset_obj_track_times(props.getId(), false);
  return props;
}
inline H5::DSetCreatPropList UntimedDatasetProps() {
  return Untimed(H5::DSetCreatPropList());
}

// A new group `name` of `parent` without times (the C++ API has no group
// creation property list on createGroup).
inline H5::Group CreateUntimedGroup(const H5::Group& parent,
                                    const std::string& name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t id =
      H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0)
    throw H5::GroupIException("CreateUntimedGroup", "H5Gcreate2 failed");
  H5::Group group(id);  // takes a reference of its own
  H5Gclose(id);
  return group;
}

}  // namespace handtrack::h5
