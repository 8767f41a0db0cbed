# Benchmark evaluations: metrics, the reinitializer's and segmenter's
# evaluations, FINGERPAINT label accuracy, ablation variants and results
# folders (handtrack-bench is their command line).
handtrack_add_library(NAME eval
  SOURCES metrics.cc results_folder.cc ablation.cc label_accuracy.cc
          reinit_eval.cc segmenter_eval.cc sequence_eval.cc
          synthetic_eval.cc fingerpaint_eval.cc
  PUBLIC_LIBS handtrack_track handtrack_train handtrack_dataset handtrack_io
              handtrack_util Eigen3::Eigen nlohmann_json::nlohmann_json)
handtrack_add_test(NAME eval/metrics SOURCES metrics_test.cc LIBS handtrack_eval)
handtrack_add_test(NAME eval/results_folder SOURCES results_folder_test.cc LIBS handtrack_eval)
handtrack_add_test(NAME eval/label_accuracy SOURCES label_accuracy_test.cc LIBS handtrack_eval)
handtrack_add_test(NAME eval/ablation SOURCES ablation_test.cc LIBS handtrack_eval)
handtrack_add_test(NAME eval/reinit_eval SOURCES reinit_eval_test.cc
  LIBS handtrack_eval handtrack_mesh)
