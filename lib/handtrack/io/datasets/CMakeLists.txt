# Public depth datasets (NYU, ICVL, MSRA15, HANDS2017, FPHA) and ours:
# readers, writers and joint maps (docs/datasets.md). Runtime: above io only.
handtrack_add_library(NAME public_datasets
  SOURCES public_dataset.cc joint_map.cc
  PUBLIC_LIBS handtrack_io handtrack_hand handtrack_image handtrack_util
  PRIVATE_LIBS ${OpenCV_LIBS} yaml-cpp nlohmann_json::nlohmann_json)
handtrack_add_test(NAME io/public_dataset SOURCES public_dataset_test.cc
  LIBS handtrack_public_datasets handtrack_dataset handtrack_render handtrack_mesh)
handtrack_add_test(NAME io/joint_map SOURCES joint_map_test.cc
  LIBS handtrack_public_datasets)
