# Offline training of the reinitializer: data preparation, segmenter,
# layer 1 and layer 2. Only handtrack-train and the evaluation link it.
handtrack_add_library(NAME train
  SOURCES reinit_data.cc train_segmenter.cc train_layer1.cc train_layer2.cc
  PUBLIC_LIBS handtrack_reinit handtrack_learn_train handtrack_learn handtrack_util
  PRIVATE_LIBS handtrack_dataset)
