#pragma once
// The one zip wrapper (libzip): a JPK archive opened read-only with its
// consistency checked, members read whole into memory. Every failure is an
// InputError naming the archive and the member.
#include <cstddef>
#include <string>
#include <vector>

struct zip;

namespace sootfit::io::instrument {

class ZipArchive {
 public:
  explicit ZipArchive(const std::string& path);
  ~ZipArchive();
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  const std::string& path() const { return path_; }
  bool has(const std::string& member) const;
  // The member's bytes; a missing member, one larger than the limit or one
  // whose data is damaged (CRC, truncation) is an InputError.
  std::string read(const std::string& member) const;
  std::vector<std::string> names() const;

 private:
  std::string path_;
  zip* archive_ = nullptr;
};

}  // namespace sootfit::io::instrument
