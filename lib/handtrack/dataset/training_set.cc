#include "handtrack/dataset/training_set.h"

#include <H5Cpp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include "handtrack/hand/skeleton.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/h5_limits.h"
#include "handtrack/util/h5_untimed.h"
#include "handtrack/util/hdf5_check.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/output.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
namespace {

constexpr int kNumKeypoints = 21;
// Largest RoI side a training set may declare.
constexpr int kMaxRoiSize = 4096;

std::string Join(const std::vector<std::string>& parts) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : ",") + p;
  return out;
}

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

void WriteStringAttribute(H5::H5Object& object, const std::string& name,
                          const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  H5::Attribute a =
      object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value);
}

template <typename T>
void WriteScalarAttribute(H5::H5Object& object, const std::string& name,
                          const H5::PredType& type, T value) {
  H5::Attribute a =
      object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, &value);
}

std::string ReadStringAttribute(const H5::H5Object& object,
                                const std::string& name) {
  H5::Attribute a = object.openAttribute(name);
  std::string value;
  a.read(a.getStrType(), value);
  return value;
}

template <typename T>
T ReadScalarAttribute(const H5::H5Object& object, const std::string& name,
                      const H5::PredType& type) {
  T value{};
  object.openAttribute(name).read(type, &value);
  return value;
}

H5::DataSet CreateDataset(H5::H5File& file, const std::string& name,
                          const H5::PredType& type,
                          const std::vector<hsize_t>& dims,
                          hsize_t chunk_samples = 256) {
  H5::DSetCreatPropList props;
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], chunk_samples));
  if (dims[0] > 0) {
    props.setChunk(int(chunk.size()), chunk.data());
    props.setShuffle();
    props.setDeflate(4);
  }
  return file.createDataSet(name, type,
                            H5::DataSpace(int(dims.size()), dims.data()),
                            h5::Untimed(props));
}

// Selects rows [first, first + rows) of a dataset whose first dimension
// indexes samples; returns the file selection and the matching memory space.
std::pair<H5::DataSpace, H5::DataSpace> SelectRows(const H5::DataSet& dataset,
                                                   long first, long rows) {
  H5::DataSpace file_space = dataset.getSpace();
  std::vector<hsize_t> dims(file_space.getSimpleExtentNdims());
  file_space.getSimpleExtentDims(dims.data());
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = hsize_t(first);
  count[0] = hsize_t(rows);
  file_space.selectHyperslab(H5S_SELECT_SET, count.data(), start.data());
  return {file_space, H5::DataSpace(int(count.size()), count.data())};
}

void WriteRows(H5::DataSet& dataset, const H5::PredType& type, long first,
               long rows, const void* data) {
  const auto [file_space, memory] = SelectRows(dataset, first, rows);
  dataset.write(data, type, memory, file_space);
}

void ReadRows(const H5::DataSet& dataset, const H5::PredType& type, long first,
              long rows, void* data) {
  const auto [file_space, memory] = SelectRows(dataset, first, rows);
  dataset.read(data, type, memory, file_space);
}

std::vector<hsize_t> Dims(const H5::DataSet& dataset) {
  H5::DataSpace space = dataset.getSpace();
  std::vector<hsize_t> dims(space.getSimpleExtentNdims());
  space.getSimpleExtentDims(dims.data());
  return dims;
}

}  // namespace

struct TrainingSetWriter::Impl {
  fs::path path, tmp;
  std::unique_ptr<OutputFile> output;  // kFresh: the temporary's owner
  TrainingSetInfo info;
  H5::H5File file;
  H5::DataSet depth, labels, box, pose, joints, rotation_bin, proto_pose;
  H5::DataSet frame_depth, frame_labels;  // with info.full_frames
  WriteMode mode = WriteMode::kFresh;
  long completed = 0;
  bool closed = false;

  void OpenDatasets() {
    depth = file.openDataSet("depth");
    labels = file.openDataSet("labels");
    box = file.openDataSet("box");
    pose = file.openDataSet("pose");
    joints = file.openDataSet("joints");
    rotation_bin = file.openDataSet("rotation_bin");
    proto_pose = file.openDataSet("proto_pose");
    if (info.full_frames) {
      frame_depth = file.openDataSet("frame_depth");
      frame_labels = file.openDataSet("frame_labels");
    }
  }
  // A resumable writer (kResumable, kResume): samples go to segment files
  // in the .partial folder, each written whole through an OutputFile, so a
  // failure or a kill never damages what earlier segments hold.
  bool segmented = false;
  std::vector<fs::path> segments;
  std::vector<long> sizes;  // samples per segment
  // Finds an interrupted run's segments (kResume).
  void OpenSegments();
  // Closes every dataset, then the file; throws when HDF5 cannot.
  void CloseFile() {
    for (H5::DataSet* d : {&depth, &labels, &box, &pose, &joints, &rotation_bin,
                           &proto_pose, &frame_depth, &frame_labels}) {
      if (d->getId() > 0) d->close();
    }
    file.close();
  }
};

// The segments of a resumable writer's .partial folder: "segment_<first
// file index>.h5", each a complete training set of its consecutive samples.
std::string SegmentName(long first) {
  char name[40];
  std::snprintf(name, sizeof(name), "segment_%012ld.h5", first);
  return name;
}

void TrainingSetWriter::Impl::OpenSegments() {
  const std::string name = tmp.string();
  if (!fs::exists(tmp)) return;
  if (!fs::is_directory(tmp)) {
    HT_THROW("cannot resume ", name,
             ": not a folder of segments (made by an older handtrack?); the "
             "file is kept: delete it to start again");
  }
  std::vector<std::pair<long, fs::path>> found;
  std::vector<long> counts;
  for (const auto& e : fs::directory_iterator(tmp)) {
    const std::string file = e.path().filename().string();
    if (file.rfind("segment_", 0) != 0 || e.path().extension() != ".h5") {
      continue;  // temporaries of a killed run are removed when writing
    }
    std::unique_ptr<TrainingSetReader> reader;
    try {
      reader = std::make_unique<TrainingSetReader>(e.path());
    } catch (const std::exception& err) {
      HT_THROW("cannot resume ", name, ": segment ", err.what(),
               " (the folder is kept; delete that segment to redo its "
               "samples)");
    }
    const TrainingSetInfo& s = reader->info();
    if (s.config_json != info.config_json || s.roi_size != info.roi_size ||
        s.total_count != info.total_count ||
        s.full_frames != info.full_frames) {
      HT_THROW("cannot resume ", name,
               ": it was made with a different configuration (",
               e.path().filename().string(),
               "); the folder is kept: delete it to start again");
    }
    found.emplace_back(s.first_index - info.first_index, e.path());
    counts.push_back(s.count);
  }
  std::vector<size_t> order(found.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return found[a].first < found[b].first;
  });
  for (size_t i : order) {
    if (found[i].first != completed) {
      HT_THROW("cannot resume ", name, ": segments do not cover samples [",
               completed, ", ", found[i].first,
               ") (the folder is kept; delete it to start again)");
    }
    if (completed + counts[i] > info.count) {
      HT_THROW("cannot resume ", name, ": ", found[i].second.string(),
               " holds samples beyond the set's ", info.count);
    }
    segments.push_back(found[i].second);
    sizes.push_back(counts[i]);
    completed += counts[i];
  }
}

TrainingSetWriter::TrainingSetWriter(const fs::path& path,
                                     const TrainingSetInfo& info,
                                     WriteMode mode)
    : impl_(std::make_unique<Impl>()) {
  H5::Exception::dontPrint();
  HT_CHECK(info.count >= 0 && info.roi_size > 0, "training set ", path.string(),
           ": need count >= 0 and roi_size > 0");
  impl_->path = path;
  impl_->info = info;
  CheckOutputFile(path);
  impl_->mode = mode;
  if (mode != WriteMode::kFresh) {
    impl_->segmented = true;
    impl_->tmp = PartialPath(path);
    if (mode == WriteMode::kResumable && fs::exists(impl_->tmp)) {
      // Never start over an interrupted run's samples unasked.
      HT_THROW(impl_->tmp.string(), " exists: an interrupted run (",
               DescribePartial(impl_->tmp),
               "); pass --resume to continue it, or delete it to start again");
    }
    impl_->OpenSegments();
    std::error_code ec;
    fs::create_directories(impl_->tmp, ec);
    if (ec) {
      HT_THROW("cannot create ", impl_->tmp.string(), ": ", ec.message());
    }
    return;
  }
  impl_->output = std::make_unique<OutputFile>(path);
  impl_->tmp = impl_->output->temporary();
  const hsize_t n = hsize_t(info.count), s = hsize_t(info.roi_size);
  const hsize_t p = hsize_t(info.pose_names.size());
  try {
    impl_->file =
        H5::H5File(impl_->tmp.string(), H5F_ACC_TRUNC, h5::UntimedFileProps());
    H5::H5File& f = impl_->file;
    impl_->depth =
        CreateDataset(f, "depth", H5::PredType::NATIVE_FLOAT, {n, s, s});
    impl_->labels =
        CreateDataset(f, "labels", H5::PredType::NATIVE_UINT8, {n, s, s});
    impl_->box = CreateDataset(f, "box", H5::PredType::NATIVE_DOUBLE, {n, 4});
    impl_->pose = CreateDataset(f, "pose", H5::PredType::NATIVE_DOUBLE, {n, p});
    impl_->joints = CreateDataset(f, "joints", H5::PredType::NATIVE_FLOAT,
                                  {n, hsize_t(kNumKeypoints), 3});
    impl_->rotation_bin =
        CreateDataset(f, "rotation_bin", H5::PredType::NATIVE_INT32, {n});
    impl_->proto_pose =
        CreateDataset(f, "proto_pose", H5::PredType::NATIVE_INT32, {n});
    if (info.full_frames) {
      const hsize_t h = hsize_t(info.camera.height),
                    w = hsize_t(info.camera.width);
      impl_->frame_depth = CreateDataset(
          f, "frame_depth", H5::PredType::NATIVE_UINT16, {n, h, w}, 8);
      impl_->frame_labels = CreateDataset(
          f, "frame_labels", H5::PredType::NATIVE_UINT8, {n, h, w}, 8);
    }
    const hsize_t bins[2] = {hsize_t(info.rotation_bins.size()), 4};
    H5::DataSet bin_set =
        f.createDataSet("rotation_bins", H5::PredType::NATIVE_DOUBLE,
                        H5::DataSpace(2, bins), h5::UntimedDatasetProps());
    std::vector<double> flat;
    for (const auto& q : info.rotation_bins)
      flat.insert(flat.end(), q.data(), q.data() + 4);
    if (!flat.empty()) bin_set.write(flat.data(), H5::PredType::NATIVE_DOUBLE);
    H5::Group root = f.openGroup("/");
    WriteStringAttribute(root, "format", kTrainingSetFormat);
    WriteScalarAttribute(root, "version", H5::PredType::NATIVE_INT32,
                         kTrainingSetVersion);
    WriteScalarAttribute(root, "roi_size", H5::PredType::NATIVE_INT32,
                         info.roi_size);
    WriteScalarAttribute(root, "count", H5::PredType::NATIVE_INT64, info.count);
    WriteScalarAttribute(root, "completed", H5::PredType::NATIVE_INT64, 0L);
    WriteScalarAttribute(root, "first_index", H5::PredType::NATIVE_INT64,
                         info.first_index);
    WriteScalarAttribute(root, "total_count", H5::PredType::NATIVE_INT64,
                         info.total_count);
    WriteScalarAttribute(root, "background_depth", H5::PredType::NATIVE_FLOAT,
                         info.background_depth);
    WriteStringAttribute(root, "pose_names", Join(info.pose_names));
    WriteStringAttribute(root, "proto_pose_names", Join(info.proto_pose_names));
    WriteStringAttribute(root, "config", info.config_json);
    WriteStringAttribute(root, "handtrack_version", Version());
    WriteScalarAttribute(root, "full_frames", H5::PredType::NATIVE_INT32,
                         int32_t(info.full_frames));
    WriteStringAttribute(root, "camera_name", info.camera.name);
    WriteScalarAttribute(root, "camera_width", H5::PredType::NATIVE_INT32,
                         info.camera.width);
    WriteScalarAttribute(root, "camera_height", H5::PredType::NATIVE_INT32,
                         info.camera.height);
    for (const auto& [name, value] :
         std::vector<std::pair<const char*, double>>{
             {"camera_fx", info.camera.fx},
             {"camera_fy", info.camera.fy},
             {"camera_cx", info.camera.cx},
             {"camera_cy", info.camera.cy},
             {"camera_min_depth", info.camera.min_depth},
             {"camera_max_depth", info.camera.max_depth}}) {
      WriteScalarAttribute(root, name, H5::PredType::NATIVE_DOUBLE, value);
    }
  } catch (const H5::Exception& e) {
    std::error_code ec;
    fs::remove(impl_->tmp, ec);
    HT_THROW("cannot create training set ", path.string(), ": ",
             e.getDetailMsg());
  }
}

TrainingSetWriter::~TrainingSetWriter() {
  if (impl_ && !impl_->closed && !impl_->segmented) {
    try {
      impl_->CloseFile();
    } catch (...) {
    }
    // kFresh: the OutputFile removes the temporary; a .partial stays.
  }
}

long TrainingSetWriter::completed() const { return impl_->completed; }

const fs::path& TrainingSetWriter::temporary_path() const { return impl_->tmp; }

void TrainingSetWriter::SetCompleted(long n) {
  HT_CHECK(n >= 0 && n <= impl_->info.count, "training set: completed ", n,
           " out of range");
  if (impl_->segmented) {
    // The segments are the record: each was synced when written.
    HT_CHECK(n == impl_->completed, "training set: completed ", n,
             " but the segments hold ", impl_->completed);
    return;
  }
  try {
    H5::Attribute a = impl_->file.openGroup("/").openAttribute("completed");
    const int64_t value = n;
    a.write(H5::PredType::NATIVE_INT64, &value);
    impl_->file.flush(H5F_SCOPE_GLOBAL);
  } catch (const H5::Exception& e) {
    HT_THROW("cannot write training set ", impl_->path.string(), ": ",
             e.getDetailMsg());
  }
  impl_->completed = n;
}

void TrainingSetWriter::Write(long first,
                              const std::vector<TrainingSample>& samples) {
  const long n = long(samples.size());
  if (n == 0) return;
  const TrainingSetInfo& info = impl_->info;
  HT_CHECK(first >= 0 && first + n <= info.count, "training set: samples [",
           first, ", ", first + n, ") out of range [0, ", info.count, ")");
  if (impl_->segmented) {
    HT_CHECK(first == impl_->completed,
             "training set: a resumable writer "
             "takes samples in order; got ",
             first, ", expected ", impl_->completed);
    TrainingSetInfo segment = info;
    segment.first_index = info.first_index + first;
    segment.count = n;
    const fs::path file = impl_->tmp / SegmentName(segment.first_index);
    TrainingSetWriter writer(file, segment);
    writer.Write(0, samples);
    writer.Close();
    impl_->segments.push_back(file);
    impl_->sizes.push_back(n);
    impl_->completed += n;
    return;
  }
  const int s = info.roi_size;
  const size_t pixels = size_t(s) * s;
  const size_t p = info.pose_names.size();
  std::vector<float> depth(n * pixels), joints(n * kNumKeypoints * 3);
  std::vector<uint8_t> labels(n * pixels);
  std::vector<double> box(n * 4), pose(n * p);
  std::vector<int32_t> bin(n), proto(n);
  for (long i = 0; i < n; ++i) {
    const TrainingSample& t = samples[i];
    HT_CHECK(t.roi_depth.width() == s && t.roi_depth.height() == s &&
                 t.roi_labels.width() == s && t.roi_labels.height() == s,
             "training set: sample ", first + i, " is not ", s, "x", s);
    HT_CHECK(size_t(t.theta.size()) == p && t.joints.cols() == kNumKeypoints,
             "training set: sample ", first + i,
             " has the wrong pose or joint count");
    std::copy(t.roi_depth.data(), t.roi_depth.data() + pixels,
              depth.data() + i * pixels);
    std::copy(t.roi_labels.data(), t.roi_labels.data() + pixels,
              labels.data() + i * pixels);
    box[4 * i] = t.box.x_min;
    box[4 * i + 1] = t.box.y_min;
    box[4 * i + 2] = t.box.x_max;
    box[4 * i + 3] = t.box.y_max;
    for (size_t k = 0; k < p; ++k) pose[i * p + k] = t.theta[k];
    for (int k = 0; k < kNumKeypoints; ++k) {
      for (int c = 0; c < 3; ++c)
        joints[(i * kNumKeypoints + k) * 3 + c] = t.joints(c, k);
    }
    bin[i] = t.rotation_bin;
    proto[i] = t.proto_pose;
  }
  if (info.full_frames) {
    const size_t frame = size_t(info.camera.width) * info.camera.height;
    std::vector<uint16_t> frame_mm(n * frame);
    std::vector<uint8_t> frame_labels(n * frame);
    for (long i = 0; i < n; ++i) {
      const TrainingSample& t = samples[i];
      HT_CHECK(t.frame_depth.size() == frame && t.frame_labels.size() == frame,
               "training set: sample ", first + i, " lacks its full frame");
      for (size_t k = 0; k < frame; ++k) {
        const float z = t.frame_depth.data()[k];
        frame_mm[i * frame + k] =
            z < info.background_depth && z > 0 && z < 65.5f
                ? uint16_t(std::lround(z * 1000.0f))
                : 0;
      }
      std::copy(t.frame_labels.data(), t.frame_labels.data() + frame,
                frame_labels.data() + i * frame);
    }
    try {
      WriteRows(impl_->frame_depth, H5::PredType::NATIVE_UINT16, first, n,
                frame_mm.data());
      WriteRows(impl_->frame_labels, H5::PredType::NATIVE_UINT8, first, n,
                frame_labels.data());
    } catch (const H5::Exception& e) {
      HT_THROW("cannot write training set ", impl_->path.string(), ": ",
               e.getDetailMsg());
    }
  }
  try {
    WriteRows(impl_->depth, H5::PredType::NATIVE_FLOAT, first, n, depth.data());
    WriteRows(impl_->labels, H5::PredType::NATIVE_UINT8, first, n,
              labels.data());
    WriteRows(impl_->box, H5::PredType::NATIVE_DOUBLE, first, n, box.data());
    WriteRows(impl_->pose, H5::PredType::NATIVE_DOUBLE, first, n, pose.data());
    WriteRows(impl_->joints, H5::PredType::NATIVE_FLOAT, first, n,
              joints.data());
    WriteRows(impl_->rotation_bin, H5::PredType::NATIVE_INT32, first, n,
              bin.data());
    WriteRows(impl_->proto_pose, H5::PredType::NATIVE_INT32, first, n,
              proto.data());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot write training set ", impl_->path.string(), ": ",
             e.getDetailMsg());
  }
}

void TrainingSetWriter::Close() {
  if (impl_->segmented) {
    Impl& m = *impl_;
    HT_CHECK(m.completed == m.info.count, "training set ", m.path.string(),
             ": closed with ", m.completed, " of ", m.info.count, " samples");
    // Join the segments into the set; the .partial folder stays until the
    // set is in place.
    TrainingSetWriter whole(m.path, m.info);
    long next = 0;
    constexpr long kChunk = 1024;
    for (const auto& file : m.segments) {
      // Each segment was written by this process or checked on resume.
      const TrainingSetReader reader(file, /*check_file=*/false);
      for (long i = 0; i < reader.info().count; i += kChunk) {
        const long n = std::min(kChunk, reader.info().count - i);
        whole.Write(next, reader.Read(i, n));
        next += n;
      }
    }
    whole.Close();
    m.closed = true;
    // Remove only what this writer made: the segments, then the folder if
    // that left it empty (a file someone else put there is kept).
    std::error_code ec;
    for (const auto& file : m.segments) fs::remove(file, ec);
    if (!fs::remove(m.tmp, ec)) {
      Log(LogLevel::kWarning,
          StrCat(m.path.string(), " is complete; ", m.tmp.string(),
                 " was kept: it holds files handtrack did not write (",
                 ec ? ec.message() : "not empty", ")"));
    }
    return;
  }
  SetCompleted(impl_->info.count);
  try {
    impl_->CloseFile();
  } catch (const H5::Exception& e) {
    HT_THROW("cannot write training set ", impl_->path.string(), ": ",
             e.getDetailMsg());
  }
  if (impl_->output) {
    impl_->output->Commit();
  } else {
    SyncFile(impl_->tmp);
    CheckOutputFile(impl_->path);
    std::error_code ec;
    fs::rename(impl_->tmp, impl_->path, ec);
    if (ec) {
      HT_THROW("cannot write training set ", impl_->path.string(),
               ": rename failed (", ec.message(), ")");
    }
  }
  impl_->closed = true;
}

fs::path PartialPath(const fs::path& path) {
  fs::path partial = path;
  partial += ".partial";
  return partial;
}

std::string DescribePartial(const fs::path& partial) {
  H5::Exception::dontPrint();
  if (fs::is_directory(partial)) {
    long samples = 0, segments = 0;
    for (const auto& e : fs::directory_iterator(partial)) {
      if (e.path().filename().string().rfind("segment_", 0) != 0) continue;
      try {
        samples += TrainingSetReader(e.path()).info().count;
        ++segments;
      } catch (const std::exception&) {
      }
    }
    return StrCat(samples, " samples done in ", segments, " segments");
  }
  try {
    CheckHdf5File(partial);
    H5::H5File file(partial.string(), H5F_ACC_RDONLY);
    H5::Group root = file.openGroup("/");
    const long completed = ReadScalarAttribute<int64_t>(
        root, "completed", H5::PredType::NATIVE_INT64);
    const long count =
        ReadScalarAttribute<int64_t>(root, "count", H5::PredType::NATIVE_INT64);
    return StrCat(completed, " of ", count, " samples done");
  } catch (const std::exception&) {
    return "unreadable";
  } catch (const H5::Exception&) {
    return "unreadable";
  }
}

struct TrainingSetReader::Impl {
  fs::path path;
  TrainingSetInfo info;
  H5::H5File file;
};

TrainingSetReader::TrainingSetReader(const fs::path& path, bool check_file)
    : impl_(std::make_unique<Impl>()) {
  H5::Exception::dontPrint();
  impl_->path = path;
  CheckFileExists(path, "training set");
  TrainingSetInfo& info = impl_->info;
  try {
    if (check_file) {
      CheckHdf5File(path);
    } else if (!H5::H5File::isHdf5(path.string())) {
      HT_THROW("not an HDF5 file");
    }
    impl_->file = H5::H5File(path.string(), H5F_ACC_RDONLY);
    H5::Group root = impl_->file.openGroup("/");
    if (!root.attrExists("format") ||
        ReadStringAttribute(root, "format") != kTrainingSetFormat) {
      HT_THROW("format is not ", kTrainingSetFormat);
    }
    const int version = ReadScalarAttribute<int32_t>(
        root, "version", H5::PredType::NATIVE_INT32);
    if (version != kTrainingSetVersion) {
      HT_THROW("unsupported ", kTrainingSetFormat, " version ", version,
               " (this build reads version ", kTrainingSetVersion, ")");
    }
    info.roi_size = ReadScalarAttribute<int32_t>(root, "roi_size",
                                                 H5::PredType::NATIVE_INT32);
    info.count =
        ReadScalarAttribute<int64_t>(root, "count", H5::PredType::NATIVE_INT64);
    info.first_index = ReadScalarAttribute<int64_t>(root, "first_index",
                                                    H5::PredType::NATIVE_INT64);
    info.total_count = ReadScalarAttribute<int64_t>(root, "total_count",
                                                    H5::PredType::NATIVE_INT64);
    info.background_depth = ReadScalarAttribute<float>(
        root, "background_depth", H5::PredType::NATIVE_FLOAT);
    info.pose_names = Split(ReadStringAttribute(root, "pose_names"));
    info.proto_pose_names =
        Split(ReadStringAttribute(root, "proto_pose_names"));
    info.config_json = ReadStringAttribute(root, "config");
    info.full_frames =
        ReadScalarAttribute<int32_t>(root, "full_frames",
                                     H5::PredType::NATIVE_INT32) != 0;
    if (ReadScalarAttribute<int64_t>(
            root, "completed", H5::PredType::NATIVE_INT64) != info.count) {
      HT_THROW(
          "incomplete: an interrupted run's file (resume it with "
          "handtrack-generate --resume)");
    }
    info.camera.name = ReadStringAttribute(root, "camera_name");
    info.camera.width = ReadScalarAttribute<int32_t>(
        root, "camera_width", H5::PredType::NATIVE_INT32);
    info.camera.height = ReadScalarAttribute<int32_t>(
        root, "camera_height", H5::PredType::NATIVE_INT32);
    info.camera.fx = ReadScalarAttribute<double>(root, "camera_fx",
                                                 H5::PredType::NATIVE_DOUBLE);
    info.camera.fy = ReadScalarAttribute<double>(root, "camera_fy",
                                                 H5::PredType::NATIVE_DOUBLE);
    info.camera.cx = ReadScalarAttribute<double>(root, "camera_cx",
                                                 H5::PredType::NATIVE_DOUBLE);
    info.camera.cy = ReadScalarAttribute<double>(root, "camera_cy",
                                                 H5::PredType::NATIVE_DOUBLE);
    info.camera.min_depth = ReadScalarAttribute<double>(
        root, "camera_min_depth", H5::PredType::NATIVE_DOUBLE);
    info.camera.max_depth = ReadScalarAttribute<double>(
        root, "camera_max_depth", H5::PredType::NATIVE_DOUBLE);
    if (info.roi_size < 1 || info.roi_size > kMaxRoiSize) {
      HT_THROW("roi_size ", info.roi_size, " out of range [1, ", kMaxRoiSize,
               "]");
    }
    if (info.count < 0 || info.first_index < 0 ||
        info.total_count < info.count ||
        info.first_index > info.total_count - info.count) {
      HT_THROW("samples [", info.first_index, ", +", info.count,
               ") do not fit the set's ", info.total_count, " samples");
    }
    if (!std::isfinite(info.background_depth) || !(info.background_depth > 0)) {
      HT_THROW("background_depth must be positive, got ",
               info.background_depth);
    }
    if (const std::string bad = info.camera.Validate(); !bad.empty())
      HT_THROW("camera: ", bad);
    if (info.full_frames) {
      const std::string bad =
          CheckImageSize(info.camera.width, info.camera.height);
      if (!bad.empty()) HT_THROW("camera: ", bad);
    }
    if (!impl_->file.nameExists("rotation_bins"))
      HT_THROW("missing dataset 'rotation_bins'");
    const H5::DataSet bins = impl_->file.openDataSet("rotation_bins");
    const auto bin_dims = Dims(bins);
    if (bin_dims.size() != 2 || bin_dims[1] != 4)
      HT_THROW("rotation_bins must be K x 4");
    h5limits::CheckStored(bins, "rotation_bins", sizeof(double));
    std::vector<double> flat(bin_dims[0] * 4);
    if (!flat.empty()) bins.read(flat.data(), H5::PredType::NATIVE_DOUBLE);
    for (size_t k = 0; k < bin_dims[0]; ++k) {
      info.rotation_bins.emplace_back(flat[4 * k], flat[4 * k + 1],
                                      flat[4 * k + 2], flat[4 * k + 3]);
      const Eigen::Vector4d& q = info.rotation_bins.back();
      if (!q.allFinite() || std::abs(q.norm() - 1.0) > 1e-3) {
        HT_THROW("rotation_bins row ", k, " is not a unit quaternion");
      }
    }
    const hsize_t n = hsize_t(info.count), s = hsize_t(info.roi_size);
    std::vector<std::pair<const char*, std::vector<hsize_t>>> expected = {
        {"depth", {n, s, s}},
        {"labels", {n, s, s}},
        {"box", {n, 4}},
        {"pose", {n, hsize_t(info.pose_names.size())}},
        {"joints", {n, hsize_t(kNumKeypoints), 3}},
        {"rotation_bin", {n}},
        {"proto_pose", {n}}};
    if (info.full_frames) {
      const hsize_t h = hsize_t(info.camera.height),
                    w = hsize_t(info.camera.width);
      expected.push_back({"frame_depth", {n, h, w}});
      expected.push_back({"frame_labels", {n, h, w}});
    }
    for (const auto& [name, dims] : expected) {
      if (!impl_->file.nameExists(name))
        HT_THROW("missing dataset '", name, "'");
      const H5::DataSet dataset = impl_->file.openDataSet(name);
      if (Dims(dataset) != dims) {
        HT_THROW("dataset '", name, "' has the wrong shape");
      }
      // What Read() converts it to is at most 8 bytes an element; the
      // stored type's size bounds what the file can back.
      h5limits::CheckStored(dataset, name, dataset.getDataType().getSize());
    }
  } catch (const Error& e) {
    HT_THROW("cannot read training set ", path.string(), ": ", e.what());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read training set ", path.string(), ": ", e.getDetailMsg(),
             " (truncated or damaged file?)");
  }
}

TrainingSetReader::~TrainingSetReader() = default;

namespace {

// Throws naming the file and the sample unless every label and index of
// `samples` (file indices first, first + 1, ...) is in range and every
// pose, joint and box finite: they index tables downstream.
void CheckSamples(const fs::path& path, const TrainingSetInfo& info, long first,
                  const std::vector<TrainingSample>& samples) {
  const int num_labels = NumPartLabels();
  for (size_t i = 0; i < samples.size(); ++i) {
    const TrainingSample& t = samples[i];
    auto fail = [&](const auto&... what) {
      HT_THROW(path.string(), ": sample ", first + long(i), ": ", what...);
    };
    auto check_index = [&](const char* name, long value, long end) {
      if (value < 0 || value >= end) {
        fail(name, " ", value, " out of range [0, ", end, ")");
      }
    };
    check_index("proto_pose", t.proto_pose, long(info.proto_pose_names.size()));
    check_index("rotation_bin", t.rotation_bin,
                long(info.rotation_bins.size()));
    auto check_labels = [&](const char* name, const LabelImage& labels) {
      for (size_t k = 0; k < labels.size(); ++k) {
        if (labels.data()[k] >= num_labels) {
          fail(name, " pixel ", k, ": part label ", int(labels.data()[k]),
               " out of range [0, ", num_labels, ")");
        }
      }
    };
    check_labels("labels", t.roi_labels);
    check_labels("frame_labels", t.frame_labels);
    if (!t.theta.allFinite()) fail("pose is not finite");
    if (!t.joints.allFinite()) fail("joints are not finite");
    if (!std::isfinite(t.box.x_min) || !std::isfinite(t.box.x_max) ||
        !std::isfinite(t.box.y_min) || !std::isfinite(t.box.y_max)) {
      fail("box is not finite");
    }
    for (float z : t.roi_depth.pixels()) {
      if (std::isnan(z)) fail("depth holds NaN");
    }
  }
}

}  // namespace

const TrainingSetInfo& TrainingSetReader::info() const { return impl_->info; }

std::vector<TrainingSample> TrainingSetReader::Read(long first,
                                                    long count) const {
  const TrainingSetInfo& info = impl_->info;
  HT_CHECK(first >= 0 && count >= 0 && count <= info.count - first,
           "training set ", impl_->path.string(), ": samples [", first, ", ",
           first + count, ") out of range [0, ", info.count, ")");
  const int s = info.roi_size;
  const size_t pixels = size_t(s) * s, p = info.pose_names.size();
  std::vector<float> depth(count * pixels), joints(count * kNumKeypoints * 3);
  std::vector<uint8_t> labels(count * pixels);
  std::vector<double> box(count * 4), pose(count * p);
  std::vector<int32_t> bin(count), proto(count);
  std::vector<TrainingSample> out(count);
  if (count == 0) return out;
  try {
    const H5::H5File& f = impl_->file;
    ReadRows(f.openDataSet("depth"), H5::PredType::NATIVE_FLOAT, first, count,
             depth.data());
    ReadRows(f.openDataSet("labels"), H5::PredType::NATIVE_UINT8, first, count,
             labels.data());
    ReadRows(f.openDataSet("box"), H5::PredType::NATIVE_DOUBLE, first, count,
             box.data());
    ReadRows(f.openDataSet("pose"), H5::PredType::NATIVE_DOUBLE, first, count,
             pose.data());
    ReadRows(f.openDataSet("joints"), H5::PredType::NATIVE_FLOAT, first, count,
             joints.data());
    ReadRows(f.openDataSet("rotation_bin"), H5::PredType::NATIVE_INT32, first,
             count, bin.data());
    ReadRows(f.openDataSet("proto_pose"), H5::PredType::NATIVE_INT32, first,
             count, proto.data());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read training set ", impl_->path.string(), ": ",
             e.getDetailMsg(), " (truncated or damaged file?)");
  }
  std::vector<uint16_t> frame_mm;
  std::vector<uint8_t> frame_labels;
  const size_t frame = size_t(info.camera.width) * info.camera.height;
  if (info.full_frames) {
    frame_mm.resize(count * frame);
    frame_labels.resize(count * frame);
    try {
      ReadRows(impl_->file.openDataSet("frame_depth"),
               H5::PredType::NATIVE_UINT16, first, count, frame_mm.data());
      ReadRows(impl_->file.openDataSet("frame_labels"),
               H5::PredType::NATIVE_UINT8, first, count, frame_labels.data());
    } catch (const H5::Exception& e) {
      HT_THROW("cannot read training set ", impl_->path.string(), ": ",
               e.getDetailMsg(), " (truncated or damaged file?)");
    }
  }
  for (long i = 0; i < count; ++i) {
    TrainingSample& t = out[i];
    if (info.full_frames) {
      t.frame_depth = DepthImage(info.camera.width, info.camera.height);
      t.frame_labels = LabelImage(info.camera.width, info.camera.height);
      for (size_t k = 0; k < frame; ++k) {
        const uint16_t mm = frame_mm[i * frame + k];
        t.frame_depth.data()[k] = mm ? mm * 0.001f : info.background_depth;
      }
      std::copy(frame_labels.begin() + i * frame,
                frame_labels.begin() + (i + 1) * frame, t.frame_labels.data());
    }
    t.roi_depth = DepthImage(s, s);
    std::copy(depth.begin() + i * pixels, depth.begin() + (i + 1) * pixels,
              t.roi_depth.data());
    t.roi_labels = LabelImage(s, s);
    std::copy(labels.begin() + i * pixels, labels.begin() + (i + 1) * pixels,
              t.roi_labels.data());
    t.box = {box[4 * i], box[4 * i + 1], box[4 * i + 2], box[4 * i + 3]};
    t.theta = Eigen::Map<const Eigen::VectorXd>(pose.data() + i * p, long(p));
    t.joints.resize(3, kNumKeypoints);
    for (int k = 0; k < kNumKeypoints; ++k) {
      for (int c = 0; c < 3; ++c)
        t.joints(c, k) = joints[(i * kNumKeypoints + k) * 3 + c];
    }
    t.rotation_bin = bin[i];
    t.proto_pose = proto[i];
  }
  CheckSamples(impl_->path, info, first, out);
  return out;
}

void MergeTrainingSets(const std::vector<fs::path>& shards,
                       const fs::path& path) {
  HT_CHECK(!shards.empty(), "merge: no shards given");
  std::vector<std::unique_ptr<TrainingSetReader>> readers;
  for (const auto& s : shards)
    readers.push_back(std::make_unique<TrainingSetReader>(s));
  std::sort(readers.begin(), readers.end(), [](const auto& a, const auto& b) {
    return a->info().first_index < b->info().first_index;
  });
  const TrainingSetInfo& first = readers.front()->info();
  long next = 0;
  for (size_t k = 0; k < readers.size(); ++k) {
    const TrainingSetInfo& info = readers[k]->info();
    const std::string name = shards[k].string();
    if (info.config_json != first.config_json ||
        info.roi_size != first.roi_size ||
        info.total_count != first.total_count) {
      HT_THROW("merge: shards come from different configurations (",
               shards.front().string(), " and another)");
    }
    if (info.first_index != next) {
      HT_THROW("merge: samples [", next, ", ", info.first_index,
               ") are missing or shards overlap");
    }
    next += info.count;
  }
  if (next != first.total_count) {
    HT_THROW("merge: shards hold ", next, " of ", first.total_count,
             " samples");
  }
  TrainingSetInfo merged = first;
  merged.count = merged.total_count;
  merged.first_index = 0;
  TrainingSetWriter writer(path, merged);
  constexpr long kChunk = 1024;
  for (const auto& r : readers) {
    for (long i = 0; i < r->info().count; i += kChunk) {
      const long n = std::min(kChunk, r->info().count - i);
      writer.Write(r->info().first_index + i, r->Read(i, n));
    }
  }
  writer.Close();
}

}  // namespace handtrack
