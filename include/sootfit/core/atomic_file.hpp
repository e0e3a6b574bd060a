#pragma once
// Writing output files so that an interrupted or failed write never leaves a
// half-written file in place of a good one: the content goes to a temporary
// file beside the target, which is then renamed onto it.
//
// Temporary names are unique per process and call: PATH.<pid>.<random>.tmp,
// created with O_CREAT | O_EXCL | O_NOFOLLOW, so two runs writing the same
// file never share a temporary file, and a file or symlink already at the
// temporary name is never opened, followed or overwritten.
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace sootfit {

// Creates a new, empty temporary file for path (PATH.<pid>.<random>.tmp) and
// returns its name: for writers that open the file by name themselves (HDF5,
// gnuplot). Throws std::runtime_error "cannot write PATH: REASON".
std::string create_temporary_file(const std::string& path);

// Calls write(stream) on a new temporary file for path, checks and closes it,
// and returns its name (not yet renamed; commit_temporary does that). Throws
// as write_file_atomic does, with the temporary file removed.
std::string write_temporary(const std::string& path, const std::function<void(std::ostream&)>& write);

// Calls write(stream) on a temporary file, checks the stream, then renames it
// onto path. A failure throws std::runtime_error "cannot write PATH: REASON"
// (one line; the system's reason, e.g. "No space left on device"); an
// exception from write propagates. Either way the temporary file is removed
// and an earlier file at path is left as it was.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_file_atomic(const std::string& path, const std::string& content);

// Renames a finished temporary file onto path (for writers that need the file
// itself, such as HDF5); throws naming both on failure.
void commit_temporary(const std::string& temporary_path, const std::string& path);

// A set of files written under temporary names first, then renamed onto their
// targets one after the other, in the order added, by commit(). A target added
// without a temporary file (an empty name) is removed at commit: the set has
// no such file. Temporary files not committed are removed with the set.
class PendingFiles {
 public:
  PendingFiles() = default;
  PendingFiles(const PendingFiles&) = delete;
  PendingFiles& operator=(const PendingFiles&) = delete;
  ~PendingFiles();
  void add(const std::string& temporary_path, const std::string& path);
  // Throws as commit_temporary does; the files not yet renamed are removed.
  void commit();

 private:
  struct File {
    std::string temporary, target;
  };
  std::vector<File> files_;
};

// Removes a file if it is there; errors are ignored (for clean-up paths).
void remove_quietly(const std::string& path);

}  // namespace sootfit
