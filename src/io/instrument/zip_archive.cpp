#include "zip_archive.hpp"

#include <zip.h>

#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

// A member of a force curve archive is at most a few tens of MB (a map's
// channel of 1e6 points of 4 bytes is 4 MB); 1 GiB is refused before reading.
constexpr zip_uint64_t kMaxMemberBytes = zip_uint64_t{1} << 30;

std::string error_text(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

}  // namespace

ZipArchive::ZipArchive(const std::string& path) : path_(path) {
  int code = 0;
  archive_ = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (archive_ == nullptr) {
    const std::string why = error_text(code);
    if (code == ZIP_ER_OPEN || code == ZIP_ER_NOENT || code == ZIP_ER_READ)
      throw InputError(path, "", "cannot open file: " + why);
    throw InputError(path, "", "not a readable zip archive (truncated or corrupt): " + why);
  }
}

ZipArchive::~ZipArchive() {
  if (archive_ != nullptr) zip_discard(archive_);
}

bool ZipArchive::has(const std::string& member) const {
  return zip_name_locate(archive_, member.c_str(), 0) >= 0;
}

std::vector<std::string> ZipArchive::names() const {
  std::vector<std::string> out;
  const zip_int64_t n = zip_get_num_entries(archive_, 0);
  for (zip_int64_t i = 0; i < n; ++i)
    if (const char* name = zip_get_name(archive_, static_cast<zip_uint64_t>(i), 0)) out.emplace_back(name);
  return out;
}

std::string ZipArchive::read(const std::string& member) const {
  const zip_int64_t index = zip_name_locate(archive_, member.c_str(), 0);
  if (index < 0) throw InputError(path_, member, "missing from the archive");
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(archive_, static_cast<zip_uint64_t>(index), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE))
    throw InputError(path_, member, std::string("cannot read the member's size: ") + zip_strerror(archive_));
  if (st.size > kMaxMemberBytes)
    throw InputError(path_, member, "the member is " + std::to_string(st.size) + " bytes; at most " +
                                        std::to_string(kMaxMemberBytes) + " are read");
  zip_file_t* file = zip_fopen_index(archive_, static_cast<zip_uint64_t>(index), 0);
  if (file == nullptr)
    throw InputError(path_, member, std::string("cannot open the member: ") + zip_strerror(archive_));
  // Read in chunks, not at the size the directory claims: a damaged directory may claim any size.
  std::string bytes;
  char chunk[65536];
  zip_int64_t n = 0;
  while (bytes.size() <= st.size && (n = zip_fread(file, chunk, sizeof chunk)) > 0) bytes.append(chunk, static_cast<std::size_t>(n));
  // zip_fread checks the CRC at the end of the data: an error then is a damaged member.
  const std::string why = zip_file_strerror(file);
  zip_fclose(file);
  if (n < 0 || bytes.size() != st.size)
    throw InputError(path_, member, "damaged member (truncated or corrupt archive): " +
                                        (n < 0 ? why : "it holds " + std::to_string(bytes.size()) + " bytes, the directory says " +
                                                           std::to_string(st.size)));
  return bytes;
}

}  // namespace sootfit::io::instrument
