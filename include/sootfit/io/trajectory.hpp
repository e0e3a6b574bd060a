#pragma once
// Trajectory output: an H5MD 1.1 file (HDF5) plus an XDMF 2 sidecar so that
// ParaView can open the particle positions as a time series.
//
// Layout of the HDF5 file (N particles, T frames, M necks):
//   /h5md                      version = [1, 1]
//        author                name = "sootfit"
//        creator               name = "sootfit", version = TrajectoryInfo::creator_version
//        modules/units         version = [1, 0], system = "SI"
//   /particles/aggregate
//        box                   dimension = 3, boundary = ["none", "none", "none"]
//        position/step         int64 [T]
//        position/time         double [T], unit "s"
//        position/value        double [T][N][3], unit "m", one frame per chunk
//        radius                double [N], unit "m" (time-independent)
//   /connectivity/necks        int32 [M][2] particle index pairs, attribute
//                              particles_group = object reference to /particles/aggregate
//   /observables/tip_position
//        step, time            hard links to /particles/aggregate/position/{step,time}
//        value                 double [T][3], unit "m"
// Strings in /h5md and box/boundary are fixed-length (H5MD 1.1); the units
// module's `unit` and `system` attributes are variable-length, as that module says.
//
// The sidecar (h5_path with the extension replaced by .xdmf) holds a temporal
// collection with one Polyvertex grid per frame; it refers to the HDF5 file by
// its file name, so keep the two files side by side.
//
// Atomicity: everything is written to `h5_path + ".tmp"` (and the sidecar to
// its own ".tmp"); close() renames both into place. So h5_path never holds a
// half-written file: until close() it does not exist (or still holds the
// previous trajectory), a killed process leaves only the .tmp behind.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sootfit::io {

struct TrajectoryInfo {
  std::size_t n_particles = 0;             // N, at least 1
  double particle_radius_m = 0.0;          // positive and finite
  std::vector<std::pair<int, int>> necks;  // initial necks, indices in [0, N)
  std::string creator_version;             // e.g. "0.1.0"
};

class TrajectoryWriter {
 public:
  // Creates h5_path + ".tmp" and writes the time-independent parts. Throws
  // std::invalid_argument for a bad info (no particle, bad radius, neck index
  // out of range) and std::runtime_error naming the path when the file cannot
  // be created (missing or unwritable directory, ...).
  TrajectoryWriter(const std::string& h5_path, const TrajectoryInfo& info);

  // Appends one frame. Throws std::invalid_argument (and writes nothing) when
  // positions_m does not hold N particles, when step is not larger than the
  // previous step, or time_s is not finite or smaller than the previous time;
  // std::logic_error after close(); std::runtime_error naming the path when
  // HDF5 fails (the writer is then broken: close() discards the file).
  void append(std::uint64_t step, double time_s, const std::vector<Eigen::Vector3d>& positions_m,
              const Eigen::Vector3d& tip_position_m);

  // Closes the HDF5 file, writes the XDMF sidecar and renames both into place.
  // A second call does nothing. On failure (or on a broken writer) the
  // temporary files are removed, nothing is renamed, and std::runtime_error
  // names the path.
  void close();

  // Not closed yet: closes as close() does, so the frames appended so far end
  // up in a valid file at h5_path. If that fails, the temporary files are
  // removed and nothing is left. Never throws.
  ~TrajectoryWriter();

  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  TrajectoryWriter(TrajectoryWriter&&) noexcept;
  TrajectoryWriter& operator=(TrajectoryWriter&&) = delete;

  std::size_t frames() const;  // frames appended so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Where close() puts the sidecar: h5_path with its extension replaced by .xdmf.
std::string xdmf_path_for(const std::string& h5_path);

}  // namespace sootfit::io
