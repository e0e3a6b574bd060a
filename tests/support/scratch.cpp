#include "scratch.hpp"

#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace sootfit::test {

namespace fs = std::filesystem;

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out.flush()) throw std::runtime_error("test: cannot write " + path.string());
}

std::set<std::string> file_names(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) names.insert(entry.path().filename().string());
  return names;
}

namespace {

// Extends path to `bytes`; true if it then occupies less than 1 MiB of disk.
bool resize_sparse(const fs::path& path, std::uintmax_t bytes) {
  std::error_code ec;
  fs::resize_file(path, bytes, ec);
  struct stat info {};
  return !ec && ::stat(path.c_str(), &info) == 0 && info.st_blocks * 512 < (1 << 20);
}

}  // namespace

bool make_sparse_file(const fs::path& path, std::uintmax_t bytes) {
  write_text(path, "");
  // A 64 MiB probe first, so that a file system without sparse files is not
  // made to write the whole size.
  const bool sparse = resize_sparse(path, std::min<std::uintmax_t>(bytes, 64 << 20)) && resize_sparse(path, bytes);
  std::error_code ignored;
  if (!sparse) fs::remove(path, ignored);
  return sparse;
}

ScratchDir::ScratchDir(const std::string& label) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = test ? std::string(test->test_suite_name()) + "_" + test->name() : "suite";
  path_ = fs::path(::testing::TempDir()) / ("sootfit_" + label + "_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

TinyTmpfs::TinyTmpfs(const fs::path& mount_point, std::uintmax_t bytes) : path_(mount_point) {
  fs::create_directories(path_);
  const std::string options = "size=" + std::to_string(bytes);
  if (::mount("tmpfs", path_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, options.c_str()) == 0) {
    mounted_ = true;
  } else {
    why_ = std::string("mounting a tmpfs is not permitted here: ") + std::strerror(errno);
  }
}

TinyTmpfs::~TinyTmpfs() {
  if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  std::error_code ignored;
  fs::remove(path_, ignored);
}

}  // namespace sootfit::test
