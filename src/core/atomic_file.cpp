#include "sootfit/core/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace sootfit {

namespace {

void remove_quietly(const std::string& path) {
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
}

// "cannot write PATH: REASON", with the system's reason when there is one
// ("No space left on device", "File too large", "Not a directory").
[[noreturn]] void fail(const std::string& path, int error) {
  throw std::runtime_error("cannot write " + path + ": " +
                           (error != 0 ? std::string(std::strerror(error)) : std::string("the write failed")));
}

}  // namespace

void commit_temporary(const std::string& temporary_path, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(temporary_path, path, ec);
  if (ec) {
    remove_quietly(temporary_path);
    throw std::runtime_error("cannot write " + path + ": renaming the finished temporary file " + temporary_path +
                             " failed: " + ec.message());
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, errno);
  try {
    errno = 0;
    write(out);
    out.flush();
  } catch (...) {
    out.close();
    remove_quietly(tmp);
    throw;
  }
  // The stream turns bad at the first write(2) that fails, and errno still
  // says why; closing writes the rest, which can fail the same way.
  bool ok = !out.fail();
  int error = ok ? 0 : errno;
  if (ok) {
    out.close();
    ok = !out.fail();
    error = errno;
  }
  if (!ok) {
    out.close();
    remove_quietly(tmp);
    fail(path, error);
  }
  commit_temporary(tmp, path);
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_file_atomic(path, [&](std::ostream& out) { out << content; });
}

}  // namespace sootfit
