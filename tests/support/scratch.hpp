#pragma once
// Files for tests: a scratch folder per test, reading a file whole, listing a
// folder, huge sparse files, and a tiny tmpfs (a real full disk) where mounting is permitted.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>

namespace sootfit::test {

std::string slurp(const std::filesystem::path& path);  // "" if it cannot be read
void write_text(const std::filesystem::path& path, const std::string& text);
std::set<std::string> file_names(const std::filesystem::path& dir);  // the entries' names
// A file of `bytes` zero bytes that occupies (almost) no disk: false, and no
// file, where the file system cannot make it sparse.
bool make_sparse_file(const std::filesystem::path& path, std::uintmax_t bytes);

// <gtest temp dir>/sootfit_<label>_<pid>_<test name>, created empty, removed
// with everything in it at the end.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& label);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// A tmpfs of `bytes` mounted on an empty folder, unmounted (and the folder
// removed) at the end. mount() needs CAP_SYS_ADMIN: where it is refused,
// mounted() is false and why() says so (tests then skip).
class TinyTmpfs {
 public:
  TinyTmpfs(const std::filesystem::path& mount_point, std::uintmax_t bytes);
  ~TinyTmpfs();
  TinyTmpfs(const TinyTmpfs&) = delete;
  TinyTmpfs& operator=(const TinyTmpfs&) = delete;
  bool mounted() const { return mounted_; }
  const std::string& why() const { return why_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  bool mounted_ = false;
  std::string why_;
};

}  // namespace sootfit::test
