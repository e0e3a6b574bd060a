#include "sootfit/io/trajectory.hpp"

#include <hdf5.h>

#include "sootfit/io/hdf5_handles.hpp"
#include "sootfit/core/atomic_file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <locale>
#include <optional>
#include <stdexcept>
#include <utility>

namespace sootfit::io {
namespace {

namespace fs = std::filesystem;


// Scalar or rank-1 dataspace.
Hid make_space(std::optional<hsize_t> length) {
  return {length ? H5Screate_simple(1, &*length, nullptr) : H5Screate(H5S_SCALAR), H5Sclose};
}

// Fixed-length, NUL-terminated ASCII strings (H5MD 1.1), or variable-length.
Hid string_type(std::size_t fixed_length, bool variable) {
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), variable ? H5T_VARIABLE : fixed_length + 1);
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  return type;
}

void write_attribute(const Checker& check, hid_t object, const char* name, hid_t type, hid_t space,
                     const void* data) {
  const std::string what = std::string("write attribute ") + name;
  Hid attribute(check(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), what),
                H5Aclose);
  if (H5Awrite(attribute.get(), type, data) < 0) check.fail(what);
}

void int_attribute(const Checker& check, hid_t object, const char* name,
                   const std::vector<int>& values, bool scalar = false) {
  Hid space = make_space(scalar ? std::nullopt : std::optional<hsize_t>(values.size()));
  write_attribute(check, object, name, H5T_NATIVE_INT, space.get(), values.data());
}

void string_attribute(const Checker& check, hid_t object, const char* name,
                      const std::vector<std::string>& values, bool scalar = true) {
  std::size_t width = 0;
  for (const auto& v : values) width = std::max(width, v.size());
  std::vector<char> buffer(values.size() * (width + 1), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) values[i].copy(&buffer[i * (width + 1)], width);
  Hid type = string_type(width, false);
  Hid space = make_space(scalar ? std::nullopt : std::optional<hsize_t>(values.size()));
  write_attribute(check, object, name, type.get(), space.get(), buffer.data());
}

// Units module: `unit` (and `system`) are scalar variable-length strings.
void vl_string_attribute(const Checker& check, hid_t object, const char* name,
                         const std::string& value) {
  Hid type = string_type(0, true);
  Hid space = make_space(std::nullopt);
  const char* data = value.c_str();
  write_attribute(check, object, name, type.get(), space.get(), &data);
}

Hid make_group(const Checker& check, hid_t parent, const char* name) {
  Hid props(check(untimed_creation_list(H5P_GROUP_CREATE), std::string("create group ") + name), H5Pclose);
  return {check(H5Gcreate2(parent, name, H5P_DEFAULT, props.get(), H5P_DEFAULT),
                std::string("create group ") + name),
          H5Gclose};
}

// A dataset of shape [0][frame_shape...] that grows along its first axis,
// chunked rows_per_chunk frames at a time.
Hid make_series(const Checker& check, hid_t parent, const char* name, hid_t type,
                const std::vector<hsize_t>& frame_shape, hsize_t rows_per_chunk) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{rows_per_chunk};
  for (hsize_t d : frame_shape) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(d);
  }
  const int rank = static_cast<int>(dims.size());
  const std::string what = std::string("create dataset ") + name;
  Hid space(check(H5Screate_simple(rank, dims.data(), max_dims.data()), what), H5Sclose);
  Hid props(check(untimed_creation_list(H5P_DATASET_CREATE), what), H5Pclose);
  if (H5Pset_chunk(props.get(), rank, chunk.data()) < 0) check.fail(what);
  return {check(H5Dcreate2(parent, name, type, space.get(), H5P_DEFAULT, props.get(), H5P_DEFAULT),
                what),
          H5Dclose};
}

// A time-independent dataset, written at once.
void write_fixed(const Checker& check, hid_t parent, const char* name, hid_t file_type,
                 hid_t mem_type, const std::vector<hsize_t>& dims, const void* data,
                 const char* unit = nullptr) {
  const std::string what = std::string("write dataset ") + name;
  Hid space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), what),
            H5Sclose);
  Hid props(check(untimed_creation_list(H5P_DATASET_CREATE), what), H5Pclose);
  Hid dataset(
      check(H5Dcreate2(parent, name, file_type, space.get(), H5P_DEFAULT, props.get(), H5P_DEFAULT),
            what),
      H5Dclose);
  if (H5Sget_simple_extent_npoints(space.get()) > 0 &&
      H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    check.fail(what);
  if (unit) vl_string_attribute(check, dataset.get(), "unit", unit);
}

// Grows `dataset` by one row along its first axis and writes `row` there.
void append_row(const Checker& check, hid_t dataset, hid_t mem_type, const void* row) {
  const std::string what = "append to a dataset";
  Hid space(check(H5Dget_space(dataset), what), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1) check.fail(what);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = dims[0];
  count[0] = 1;
  dims[0] += 1;
  if (H5Dset_extent(dataset, dims.data()) < 0) check.fail(what);
  space = Hid(check(H5Dget_space(dataset), what), H5Sclose);
  Hid memory(check(H5Screate_simple(rank, count.data(), nullptr), what), H5Sclose);
  if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                          nullptr) < 0 ||
      H5Dwrite(dataset, mem_type, memory.get(), space.get(), H5P_DEFAULT, row) < 0)
    check.fail(what);
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    // clang-format off
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
    // clang-format on
  }
  return out;
}

// Writes the sidecar to a temporary file for path and returns its name.
std::string write_xdmf(const std::string& path, const std::string& h5_name, std::size_t n,
                       const std::vector<double>& times) {
  return write_temporary(path, [&](std::ostream& out) {
  out.imbue(std::locale::classic());
  out.precision(std::numeric_limits<double>::max_digits10);
  const std::string h5 = xml_escape(h5_name);
  const std::size_t t = times.size();
  out << "<?xml version=\"1.0\" ?>\n"
         "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<Xdmf Version=\"2.0\">\n"
         "  <Domain>\n"
         "    <Grid Name=\"aggregate\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < t; ++k) {
    out << "      <Grid Name=\"frame " << k << "\" GridType=\"Uniform\">\n"
        << "        <Time Value=\"" << times[k] << "\"/>\n"
        << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\"/>\n"
        << "        <Geometry GeometryType=\"XYZ\">\n"
        << "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"1 " << n << " 3\">\n"
        << "            <DataItem Dimensions=\"3 3\" Format=\"XML\">" << k << " 0 0 1 1 1 1 " << n
        << " 3</DataItem>\n"
        << "            <DataItem Dimensions=\"" << t << ' ' << n
        << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
        << ":/particles/aggregate/position/value</DataItem>\n"
        << "          </DataItem>\n"
        << "        </Geometry>\n"
        << "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
        << "          <DataItem Dimensions=\"" << n
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
        << ":/particles/aggregate/radius</DataItem>\n"
        << "        </Attribute>\n"
        << "      </Grid>\n";
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  });
}

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  return fs::path(h5_path).replace_extension(".xdmf").string();
}

struct TrajectoryWriter::Impl {
  Impl(const std::string& path, std::size_t n_particles)
      : h5_path(path),
        tmp_path(create_temporary_file(path)),
        xdmf_path(xdmf_path_for(path)),
        n(n_particles),
        check("trajectory", path) {}

  std::string h5_path, tmp_path, xdmf_path, xdmf_tmp;
  std::size_t n;
  Checker check;
  Hid file;
  Hid step, time, position, tip;  // the datasets that grow
  std::vector<double> times;
  std::uint64_t last_step = 0;
  bool closed = false;
  bool broken = false;

  // Datasets first, then the file; false when HDF5 reported an error.
  bool close_hdf5_quietly() {
    bool ok = true;
    for (Hid* id : {&step, &time, &position, &tip, &file}) ok = id->reset() && ok;
    return ok;
  }
  void discard() {
    close_hdf5_quietly();
    std::error_code ignored;
    fs::remove(tmp_path, ignored);
    if (!xdmf_tmp.empty()) fs::remove(xdmf_tmp, ignored);
  }
};

TrajectoryWriter::TrajectoryWriter(const std::string& h5_path, const TrajectoryInfo& info) {
  if (info.n_particles == 0)
    throw std::invalid_argument("trajectory " + h5_path + ": no particles");
  if (!(info.particle_radius_m > 0.0) || !std::isfinite(info.particle_radius_m))
    throw std::invalid_argument("trajectory " + h5_path + ": particle radius must be positive");
  for (const auto& [a, b] : info.necks)
    if (a < 0 || b < 0 || static_cast<std::size_t>(a) >= info.n_particles ||
        static_cast<std::size_t>(b) >= info.n_particles)
      throw std::invalid_argument("trajectory " + h5_path + ": neck (" + std::to_string(a) + ", " +
                                  std::to_string(b) + ") refers to a missing particle");

  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported through exceptions
  impl_ = std::make_unique<Impl>(h5_path, info.n_particles);
  Impl& w = *impl_;
  const Checker& check = w.check;
  try {
    // HDF5 1.8 file format (superblock version 2), as H5MD recommends.
    Hid fapl(check(H5Pcreate(H5P_FILE_ACCESS), "create " + w.tmp_path), H5Pclose);
    H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
    Hid fcpl(check(untimed_creation_list(H5P_FILE_CREATE), "create " + w.tmp_path), H5Pclose);  // the root group
    w.file = Hid(check(H5Fcreate(w.tmp_path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()),
                       "create " + w.tmp_path),
                 H5Fclose);
    const hid_t root = w.file.get();

    Hid h5md = make_group(check, root, "h5md");
    int_attribute(check, h5md.get(), "version", {1, 1});
    string_attribute(check, make_group(check, h5md.get(), "author").get(), "name", {"sootfit"});
    Hid creator = make_group(check, h5md.get(), "creator");
    string_attribute(check, creator.get(), "name", {"sootfit"});
    string_attribute(check, creator.get(), "version", {info.creator_version});
    Hid modules = make_group(check, h5md.get(), "modules");
    Hid units = make_group(check, modules.get(), "units");
    int_attribute(check, units.get(), "version", {1, 0});
    vl_string_attribute(check, units.get(), "system", "SI");

    const hsize_t n = info.n_particles;
    Hid particles = make_group(check, root, "particles");
    Hid aggregate = make_group(check, particles.get(), "aggregate");
    Hid box = make_group(check, aggregate.get(), "box");
    int_attribute(check, box.get(), "dimension", {3}, true);
    string_attribute(check, box.get(), "boundary", {"none", "none", "none"}, false);

    Hid position = make_group(check, aggregate.get(), "position");
    w.step = make_series(check, position.get(), "step", H5T_STD_I64LE, {}, 1024);
    w.time = make_series(check, position.get(), "time", H5T_IEEE_F64LE, {}, 1024);
    vl_string_attribute(check, w.time.get(), "unit", "s");
    w.position = make_series(check, position.get(), "value", H5T_IEEE_F64LE, {n, 3}, 1);
    vl_string_attribute(check, w.position.get(), "unit", "m");

    const std::vector<double> radii(info.n_particles, info.particle_radius_m);
    write_fixed(check, aggregate.get(), "radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n},
                radii.data(), "m");

    Hid connectivity = make_group(check, root, "connectivity");
    std::vector<int> pairs;
    for (const auto& [a, b] : info.necks) pairs.insert(pairs.end(), {a, b});
    write_fixed(check, connectivity.get(), "necks", H5T_STD_I32LE, H5T_NATIVE_INT,
                {info.necks.size(), 2}, pairs.data());
    hobj_ref_t particles_group;
    check(H5Rcreate(&particles_group, root, "/particles/aggregate", H5R_OBJECT, -1),
          "reference /particles/aggregate");
    Hid necks(check(H5Dopen2(connectivity.get(), "necks", H5P_DEFAULT), "open necks"), H5Dclose);
    Hid scalar = make_space(std::nullopt);
    write_attribute(check, necks.get(), "particles_group", H5T_STD_REF_OBJ, scalar.get(),
                    &particles_group);

    // The tip is sampled with the particles: its step and time are hard links.
    Hid observables = make_group(check, root, "observables");
    Hid tip = make_group(check, observables.get(), "tip_position");
    for (const char* name : {"step", "time"})
      check(H5Lcreate_hard(position.get(), name, tip.get(), name, H5P_DEFAULT, H5P_DEFAULT),
            std::string("link observables/tip_position/") + name);
    w.tip = make_series(check, tip.get(), "value", H5T_IEEE_F64LE, {3}, 1024);
    vl_string_attribute(check, w.tip.get(), "unit", "m");
  } catch (...) {
    w.discard();
    throw;
  }
}

TrajectoryWriter::TrajectoryWriter(TrajectoryWriter&&) noexcept = default;

TrajectoryWriter::~TrajectoryWriter() {
  if (!impl_ || impl_->closed) return;
  try {
    close();
  } catch (...) {
    impl_->discard();
  }
}

std::size_t TrajectoryWriter::frames() const { return impl_ ? impl_->times.size() : 0; }

void TrajectoryWriter::append(std::uint64_t step, double time_s,
                              const std::vector<Eigen::Vector3d>& positions_m,
                              const Eigen::Vector3d& tip_position_m) {
  if (!impl_ || impl_->closed) throw std::logic_error("trajectory: append after close()");
  Impl& w = *impl_;
  const std::string where =
      "trajectory " + w.h5_path + ": frame " + std::to_string(w.times.size()) + ": ";
  if (w.broken) throw std::logic_error(where + "an earlier write failed");
  if (positions_m.size() != w.n)
    throw std::invalid_argument(where + std::to_string(positions_m.size()) + " positions for " +
                                std::to_string(w.n) + " particles");
  if (!w.times.empty() && step <= w.last_step)
    throw std::invalid_argument(where + "step " + std::to_string(step) + " does not follow step " +
                                std::to_string(w.last_step));
  if (!std::isfinite(time_s) || (!w.times.empty() && time_s < w.times.back()))
    throw std::invalid_argument(where + "time must be finite and not decrease");

  std::vector<double> flat(3 * w.n);
  for (std::size_t i = 0; i < w.n; ++i)
    for (int d = 0; d < 3; ++d) flat[3 * i + static_cast<std::size_t>(d)] = positions_m[i][d];
  const std::int64_t step64 = static_cast<std::int64_t>(step);
  try {
    append_row(w.check, w.step.get(), H5T_NATIVE_INT64, &step64);
    append_row(w.check, w.time.get(), H5T_NATIVE_DOUBLE, &time_s);
    append_row(w.check, w.position.get(), H5T_NATIVE_DOUBLE, flat.data());
    append_row(w.check, w.tip.get(), H5T_NATIVE_DOUBLE, tip_position_m.data());
  } catch (...) {
    w.broken = true;  // the datasets may now disagree in length
    throw;
  }
  w.times.push_back(time_s);
  w.last_step = step;
}

void TrajectoryWriter::close() {
  if (!impl_ || impl_->closed) return;
  Impl& w = *impl_;
  w.closed = true;
  try {
    if (w.broken)
      throw std::runtime_error("trajectory " + w.h5_path +
                               ": an earlier write failed; the file was discarded");
    if (!w.close_hdf5_quietly()) w.check.fail("close " + w.tmp_path);
    w.xdmf_tmp = write_xdmf(w.xdmf_path, fs::path(w.h5_path).filename().string(), w.n, w.times);
    const std::pair<std::string, std::string> renames[] = {{w.tmp_path, w.h5_path},
                                                           {w.xdmf_tmp, w.xdmf_path}};
    for (const auto& [from, to] : renames) {
      std::error_code ec;
      fs::rename(from, to, ec);
      if (ec)
        throw std::runtime_error("trajectory " + w.h5_path + ": cannot rename " + from + " to " +
                                 to + ": " + ec.message());
    }
  } catch (...) {
    w.discard();
    throw;
  }
}

}  // namespace sootfit::io
