#pragma once
// Small helpers over the HDF5 C API shared by the project's HDF5 writers:
// identifiers closed by RAII, and checked calls that throw with the file name.
#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace sootfit::io {

// One HDF5 identifier, closed by its own H5?close when it goes out of scope.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hid(Hid&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Hid& operator=(Hid&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }
  hid_t get() const { return id_; }
  // Closes now; returns false when HDF5 reports an error.
  bool reset() {
    const hid_t id = std::exchange(id_, H5I_INVALID_HID);
    return id < 0 || closer_(id) >= 0;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// A new creation property list of class H5P_FILE_CREATE (for the root
// group), H5P_GROUP_CREATE or H5P_DATASET_CREATE that records no modification times (negative on
// failure; the caller closes it). HDF5 stamps every object with its creation
// time by default, so two identical runs would give files that differ there.
inline hid_t untimed_creation_list(hid_t property_class) {
  const hid_t list = H5Pcreate(property_class);
  if (list >= 0 && H5Pset_obj_track_times(list, false) < 0) {
    H5Pclose(list);
    return -1;
  }
  return list;
}

// The most specific message on HDF5's error stack, on one line; for a failed
// system call its head and the system's reason, e.g. "unable to open file: No
// such file or directory" or "file write failed: No space left on device".
inline std::string hdf5_error() {
  std::string message;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* err, void* out) -> herr_t {
        if (n == 0 && err->desc) *static_cast<std::string*>(out) = err->desc;
        return 0;
      },
      &message);
  H5Eclear2(H5E_DEFAULT);
  if (message.empty()) return "unknown HDF5 error";
  // A failed read or write: "file write failed: time = ..., errno = 28, error
  // message = 'No space left on device', buf = ...". Keep its head and the
  // system's reason, on one line.
  const std::string system = "error message = '";
  const std::size_t at = message.find(system);
  if (at != std::string::npos) {
    const std::size_t begin = at + system.size();
    message = message.substr(0, message.find(':')) + ": " + message.substr(begin, message.find('\'', begin) - begin);
  }
  for (char& c : message) c = c == '\n' ? ' ' : c;
  return message;
}

// Every HDF5 call goes through one of these: a negative result throws
// std::runtime_error naming what is written ("trajectory <path>") and what
// was being done.
class Checker {
 public:
  Checker() = default;
  Checker(std::string what_file, std::string path) : label_(std::move(what_file)), path_(std::move(path)) {}
  hid_t operator()(hid_t id, const std::string& what) const {
    if (id < 0) fail(what);
    return id;
  }
  void status(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(label_ + " " + path_ + ": cannot " + what + ": " + hdf5_error());
  }
  const std::string& path() const { return path_; }

 private:
  std::string label_;
  std::string path_;
};

}  // namespace sootfit::io
