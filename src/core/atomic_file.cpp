#include "sootfit/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <ext/stdio_filebuf.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace sootfit {

namespace {

// "cannot write PATH: REASON", with the system's reason when there is one
// ("No space left on device", "File too large", "Not a directory").
[[noreturn]] void fail(const std::string& path, int error) {
  throw std::runtime_error("cannot write " + path + ": " +
                           (error != 0 ? std::string(std::strerror(error)) : std::string("the write failed")));
}

// PATH.<pid>.<16 hex digits>.tmp
std::string temporary_name(const std::string& path) {
  static thread_local std::mt19937_64 random{std::random_device{}() ^ (static_cast<std::uint64_t>(::getpid()) << 32)};
  char suffix[40];
  std::snprintf(suffix, sizeof suffix, ".%ld.%016llx.tmp", static_cast<long>(::getpid()),
                static_cast<unsigned long long>(random()));
  return path + suffix;
}

// Opens a new temporary file for path for writing; sets name. O_EXCL makes a
// name that exists already (a file, or a symlink, dangling or not) fail with
// EEXIST, and then another name is tried.
int open_temporary(const std::string& path, std::string& name) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    name = temporary_name(path);
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    if (errno != EEXIST) fail(path, errno);
  }
  fail(path, EEXIST);
}

}  // namespace

void remove_quietly(const std::string& path) {
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
}

std::string create_temporary_file(const std::string& path) {
  std::string name;
  const int fd = open_temporary(path, name);
  if (::close(fd) != 0) {
    const int error = errno;
    remove_quietly(name);
    fail(path, error);
  }
  return name;
}

void commit_temporary(const std::string& temporary_path, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(temporary_path, path, ec);
  if (ec) {
    remove_quietly(temporary_path);
    throw std::runtime_error("cannot write " + path + ": renaming the finished temporary file " + temporary_path +
                             " failed: " + ec.message());
  }
}

std::string write_temporary(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::string tmp;
  const int fd = open_temporary(path, tmp);
  // The buffer owns the descriptor from here and closes it.
  __gnu_cxx::stdio_filebuf<char> buffer(fd, std::ios::out | std::ios::binary, 1 << 16);
  std::ostream out(&buffer);
  try {
    errno = 0;
    write(out);
    out.flush();
  } catch (...) {
    buffer.close();
    remove_quietly(tmp);
    throw;
  }
  // The stream turns bad at the first write(2) that fails, and errno still
  // says why; closing writes the rest, which can fail the same way.
  bool ok = !out.fail();
  int error = ok ? 0 : errno;
  if (ok) {
    errno = 0;
    ok = buffer.close() != nullptr;
    error = errno;
  } else {
    buffer.close();
  }
  if (!ok) {
    remove_quietly(tmp);
    fail(path, error);
  }
  return tmp;
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  commit_temporary(write_temporary(path, write), path);
}

PendingFiles::~PendingFiles() {
  for (const File& f : files_) {
    if (!f.temporary.empty()) remove_quietly(f.temporary);
  }
}

void PendingFiles::add(const std::string& temporary_path, const std::string& path) {
  files_.push_back({temporary_path, path});
}

void PendingFiles::commit() {
  std::vector<File> files;
  files.swap(files_);
  for (std::size_t k = 0; k < files.size(); ++k) {
    try {
      if (files[k].temporary.empty()) {
        remove_quietly(files[k].target);
      } else {
        commit_temporary(files[k].temporary, files[k].target);
      }
    } catch (...) {
      files_.assign(files.begin() + static_cast<std::ptrdiff_t>(k) + 1, files.end());  // removed by the destructor
      throw;
    }
  }
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_file_atomic(path, [&](std::ostream& out) { out << content; });
}

}  // namespace sootfit
