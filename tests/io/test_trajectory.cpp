#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/scratch.hpp"
#include "sootfit/io/trajectory.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::io::TrajectoryInfo;
using sootfit::io::TrajectoryWriter;
using sootfit::test::slurp;

constexpr std::size_t kParticles = 3;
constexpr std::size_t kFrames = 5;
constexpr double kRadius = 14e-9;

// The sample trajectory: frame k, particle i, component d.
std::uint64_t step_of(std::size_t k) { return 1000 + 10 * k; }
double time_of(std::size_t k) { return 2.5e-10 * static_cast<double>(k); }
double coordinate(std::size_t k, std::size_t i, int d) {
  return 1e-9 * (static_cast<double>(k) + 0.1 * static_cast<double>(i) + 0.01 * d) / 3.0;
}
Eigen::Vector3d tip_of(std::size_t k) { return {0.0, 1e-10, 5e-8 - 1e-9 * static_cast<double>(k)}; }

TrajectoryInfo sample_info() { return {kParticles, kRadius, {{0, 1}, {1, 2}}, "0.1.0"}; }

void append_frame(TrajectoryWriter& writer, std::size_t k) {
  std::vector<Eigen::Vector3d> positions(kParticles);
  for (std::size_t i = 0; i < kParticles; ++i)
    for (int d = 0; d < 3; ++d) positions[i][d] = coordinate(k, i, d);
  writer.append(step_of(k), time_of(k), positions, tip_of(k));
}

// --- Reading back with the HDF5 C API --------------------------------------

struct Id {  // closes an HDF5 identifier at scope exit
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
};

template <class T>
struct Array {
  std::vector<hsize_t> shape;
  std::vector<T> values;
};

template <class T>
Array<T> read_dataset(hid_t file, const std::string& path, hid_t mem_type) {
  Id dataset{H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose};
  if (dataset.id < 0) throw std::runtime_error("no dataset " + path);
  Id space{H5Dget_space(dataset.id), H5Sclose};
  Array<T> out;
  out.shape.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.id)));
  H5Sget_simple_extent_dims(space.id, out.shape.data(), nullptr);
  out.values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  if (!out.values.empty())
    H5Dread(dataset.id, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data());
  return out;
}

// Scalar or rank-1 string attribute, fixed- or variable-length.
std::vector<std::string> read_strings(hid_t file, const std::string& object, const char* name) {
  Id attribute{H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attribute.id < 0) throw std::runtime_error("no attribute " + object + "@" + name);
  Id type{H5Aget_type(attribute.id), H5Tclose};
  Id space{H5Aget_space(attribute.id), H5Sclose};
  const auto count = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id));
  std::vector<std::string> out;
  if (H5Tis_variable_str(type.id) > 0) {
    std::vector<char*> buffer(count);
    Id mem{H5Tcopy(H5T_C_S1), H5Tclose};
    H5Tset_size(mem.id, H5T_VARIABLE);
    H5Aread(attribute.id, mem.id, buffer.data());
    for (char* s : buffer) out.emplace_back(s);
    H5Dvlen_reclaim(mem.id, space.id, H5P_DEFAULT, buffer.data());
  } else {
    const std::size_t width = H5Tget_size(type.id);
    std::vector<char> buffer(count * width);
    H5Aread(attribute.id, type.id, buffer.data());
    for (std::size_t i = 0; i < count; ++i)
      out.emplace_back(std::string(&buffer[i * width], width).c_str());
  }
  return out;
}

std::vector<int> read_ints(hid_t file, const std::string& object, const char* name) {
  Id attribute{H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attribute.id < 0) throw std::runtime_error("no attribute " + object + "@" + name);
  Id space{H5Aget_space(attribute.id), H5Sclose};
  std::vector<int> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  H5Aread(attribute.id, H5T_NATIVE_INT, out.data());
  return out;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class Trajectory : public ::testing::Test {
 protected:
  void SetUp() override { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  void TearDown() override {
    // A test may leave the folder read-only; the ScratchDir then removes it.
    std::error_code ignored;
    fs::permissions(dir_, fs::perms::owner_all, ignored);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // The targets of the temporary files in the folder ("run.h5" for run.h5.<pid>.<random>.tmp).
  std::vector<std::string> temporaries() const {
    std::vector<std::string> out;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (!name.ends_with(".tmp")) continue;
      const std::string without = name.substr(0, name.size() - 4);
      const std::string target = without.substr(0, without.rfind('.'));
      out.push_back(target.substr(0, target.rfind('.')));
    }
    return out;
  }

  // Writes the sample (kFrames frames) to name and closes it.
  std::string write_sample(const std::string& name) const {
    TrajectoryWriter writer(path(name), sample_info());
    for (std::size_t k = 0; k < kFrames; ++k) append_frame(writer, k);
    writer.close();
    return path(name);
  }

  const sootfit::test::ScratchDir scratch_{"trajectory"};
  const fs::path& dir_ = scratch_.path();
};

// HDF5 stamps objects with their creation time unless told not to: two
// writes of the same frames, more than a second apart (the stamps' unit),
// must give byte-identical files.
TEST_F(Trajectory, IdenticalWritesGiveByteIdenticalFiles) {
  const std::string first = write_sample("first.h5");
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  const std::string second = write_sample("second.h5");
  EXPECT_EQ(sootfit::test::slurp(first), sootfit::test::slurp(second));
}

// The H5MD groups, attributes and datasets hold exactly what was appended.
TEST_F(Trajectory, H5mdFileHoldsWhatWasAppended) {
  const std::string h5 = write_sample("sample.h5");
  Id file{H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(file.id, 0);

  EXPECT_EQ(read_ints(file.id, "/h5md", "version"), (std::vector<int>{1, 1}));
  EXPECT_EQ(read_strings(file.id, "/h5md/author", "name"), std::vector<std::string>{"sootfit"});
  EXPECT_EQ(read_strings(file.id, "/h5md/creator", "name"), std::vector<std::string>{"sootfit"});
  EXPECT_EQ(read_strings(file.id, "/h5md/creator", "version"), std::vector<std::string>{"0.1.0"});
  EXPECT_EQ(read_ints(file.id, "/particles/aggregate/box", "dimension"), std::vector<int>{3});
  EXPECT_EQ(read_strings(file.id, "/particles/aggregate/box", "boundary"),
            (std::vector<std::string>{"none", "none", "none"}));
  EXPECT_EQ(read_strings(file.id, "/particles/aggregate/position/value", "unit"),
            std::vector<std::string>{"m"});

  // step and time, for the particles and (hard-linked) for the tip.
  for (const std::string element : {"/particles/aggregate/position", "/observables/tip_position"}) {
    SCOPED_TRACE(element);
    const auto step = read_dataset<std::int64_t>(file.id, element + "/step", H5T_NATIVE_INT64);
    const auto time = read_dataset<double>(file.id, element + "/time", H5T_NATIVE_DOUBLE);
    ASSERT_EQ(step.shape, std::vector<hsize_t>{kFrames});
    ASSERT_EQ(time.shape, std::vector<hsize_t>{kFrames});
    for (std::size_t k = 0; k < kFrames; ++k) {
      EXPECT_EQ(step.values[k], static_cast<std::int64_t>(step_of(k)));
      EXPECT_EQ(time.values[k], time_of(k));
    }
  }

  const auto value =
      read_dataset<double>(file.id, "/particles/aggregate/position/value", H5T_NATIVE_DOUBLE);
  ASSERT_EQ(value.shape, (std::vector<hsize_t>{kFrames, kParticles, 3}));
  for (std::size_t k = 0; k < kFrames; ++k)
    for (std::size_t i = 0; i < kParticles; ++i)
      for (int d = 0; d < 3; ++d)
        EXPECT_EQ(value.values[(k * kParticles + i) * 3 + static_cast<std::size_t>(d)],
                  coordinate(k, i, d));

  const auto tip =
      read_dataset<double>(file.id, "/observables/tip_position/value", H5T_NATIVE_DOUBLE);
  ASSERT_EQ(tip.shape, (std::vector<hsize_t>{kFrames, 3}));
  for (std::size_t k = 0; k < kFrames; ++k)
    for (int d = 0; d < 3; ++d)
      EXPECT_EQ(tip.values[3 * k + static_cast<std::size_t>(d)], tip_of(k)[d]);

  const auto radius =
      read_dataset<double>(file.id, "/particles/aggregate/radius", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(radius.shape, std::vector<hsize_t>{kParticles});
  EXPECT_EQ(radius.values, std::vector<double>(kParticles, kRadius));

  const auto necks = read_dataset<int>(file.id, "/connectivity/necks", H5T_NATIVE_INT);
  EXPECT_EQ(necks.shape, (std::vector<hsize_t>{2, 2}));
  EXPECT_EQ(necks.values, (std::vector<int>{0, 1, 1, 2}));

  // particles_group is an object reference to /particles/aggregate.
  Id attribute{
      H5Aopen_by_name(file.id, "/connectivity/necks", "particles_group", H5P_DEFAULT, H5P_DEFAULT),
      H5Aclose};
  hobj_ref_t reference;
  ASSERT_GE(H5Aread(attribute.id, H5T_STD_REF_OBJ, &reference), 0);
  Id group{H5Rdereference2(file.id, H5P_DEFAULT, H5R_OBJECT, &reference), H5Oclose};
  char name[64] = {};
  H5Iget_name(group.id, name, sizeof name);
  EXPECT_STREQ(name, "/particles/aggregate");
}

// The sidecar has one uniform grid per frame, each pointing into the HDF5 file.
TEST_F(Trajectory, XdmfSidecarHasOneGridPerFrame) {
  write_sample("sample.h5");
  ASSERT_TRUE(fs::exists(path("sample.xdmf")));
  const std::string xdmf = slurp(path("sample.xdmf"));
  EXPECT_NE(xdmf.find("<Xdmf"), std::string::npos);
  EXPECT_EQ(count_of(xdmf, "CollectionType=\"Temporal\""), 1u);
  EXPECT_EQ(count_of(xdmf, "GridType=\"Uniform\""), kFrames);
  EXPECT_EQ(count_of(xdmf, "<Time Value="), kFrames);
  EXPECT_EQ(count_of(xdmf, "sample.h5:/particles/aggregate/position/value"), kFrames);
  EXPECT_EQ(count_of(xdmf, "TopologyType=\"Polyvertex\" NumberOfElements=\"3\""), kFrames);
  EXPECT_NE(xdmf.find(">4 0 0 1 1 1 1 3 3</DataItem>"), std::string::npos);  // last frame's slab
  EXPECT_NE(xdmf.find("sample.h5:/particles/aggregate/radius"), std::string::npos);
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
}

// Until close() the data go to a temporary file (run.h5.<pid>.<random>.tmp);
// the previous file at h5_path stays untouched.
TEST_F(Trajectory, FinalPathIsReplacedOnlyByClose) {
  std::ofstream(path("run.h5")) << "previous";
  TrajectoryWriter writer(path("run.h5"), sample_info());
  append_frame(writer, 0);
  EXPECT_EQ(temporaries(), std::vector<std::string>{"run.h5"});
  EXPECT_EQ(slurp(path("run.h5")), "previous");
  writer.close();
  EXPECT_GT(H5Fis_hdf5(path("run.h5").c_str()), 0);
  EXPECT_EQ(temporaries(), std::vector<std::string>{});
  EXPECT_NO_THROW(writer.close());  // a second close does nothing
  EXPECT_THROW(append_frame(writer, 1), std::logic_error);
}

// A writer destroyed without close() finishes the file: a valid trajectory of
// the frames appended so far, with its sidecar.
TEST_F(Trajectory, DestructorWithoutCloseLeavesAValidFile) {
  {
    TrajectoryWriter writer(path("partial.h5"), sample_info());
    append_frame(writer, 0);
    append_frame(writer, 1);
  }
  Id file{H5Fopen(path("partial.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(file.id, 0);
  const auto value =
      read_dataset<double>(file.id, "/particles/aggregate/position/value", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(value.shape, (std::vector<hsize_t>{2, kParticles, 3}));
  EXPECT_EQ(count_of(slurp(path("partial.xdmf")), "GridType=\"Uniform\""), 2u);
  EXPECT_EQ(temporaries(), std::vector<std::string>{});
}

// A missing directory: std::runtime_error naming the path, nothing created.
TEST_F(Trajectory, MissingDirectoryThrowsNamingThePath) {
  const std::string h5 = path("no/such/dir/t.h5");
  try {
    TrajectoryWriter writer(h5, sample_info());
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(h5), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path("no")));
}

// A read-only directory: std::runtime_error naming the path.
TEST_F(Trajectory, UnwritableDirectoryThrowsNamingThePath) {
  const fs::path locked = dir_ / "locked";
  fs::create_directory(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(locked.c_str(), W_OK) == 0)
    GTEST_SKIP() << "running with permission override (root)";
  const std::string h5 = (locked / "t.h5").string();
  try {
    TrajectoryWriter writer(h5, sample_info());
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(h5), std::string::npos) << e.what();
  }
  fs::permissions(locked, fs::perms::owner_all);
  EXPECT_TRUE(fs::is_empty(locked));
}

// Bad input throws std::invalid_argument; a rejected frame leaves the writer usable.
TEST_F(Trajectory, RejectsBadInput) {
  TrajectoryInfo info = sample_info();
  info.n_particles = 0;
  EXPECT_THROW(TrajectoryWriter(path("a.h5"), info), std::invalid_argument);
  info = sample_info();
  info.particle_radius_m = -1.0;
  EXPECT_THROW(TrajectoryWriter(path("a.h5"), info), std::invalid_argument);
  info = sample_info();
  info.necks.push_back({2, 3});
  EXPECT_THROW(TrajectoryWriter(path("a.h5"), info), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir_));

  TrajectoryWriter writer(path("a.h5"), sample_info());
  append_frame(writer, 0);
  EXPECT_THROW(writer.append(step_of(1), time_of(1), {Eigen::Vector3d::Zero()}, tip_of(1)),
               std::invalid_argument);
  EXPECT_THROW(append_frame(writer, 0), std::invalid_argument);  // step does not increase
  append_frame(writer, 1);
  writer.close();
  Id file{H5Fopen(path("a.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  EXPECT_EQ(
      read_dataset<double>(file.id, "/particles/aggregate/position/time", H5T_NATIVE_DOUBLE).values,
      (std::vector<double>{time_of(0), time_of(1)}));
}

}  // namespace
