#pragma once
// Writing output files so that an interrupted or failed write never leaves a
// half-written file in place of a good one: the content goes to a temporary
// file beside the target, which is then renamed onto it.
#include <functional>
#include <ostream>
#include <string>

namespace sootfit {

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

}  // namespace sootfit
