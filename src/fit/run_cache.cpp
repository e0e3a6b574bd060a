#include "sootfit/fit/run_cache.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/sha256.hpp"

namespace sootfit::fit {

namespace {

// An entry: this line, the key, a newline, the SHA-256 of key and payload
// (hex), a newline, then the payload (the encoded outcome).
constexpr std::string_view kMagic = "sootfit evaluation cache entry 1\n";

std::string checksum(const std::string& key, const std::string& payload) {
  return Sha256().add(key).add("\n").add(payload).hex();
}

}  // namespace

RunCache::RunCache(std::string folder) : folder_(std::move(folder)) { std::filesystem::create_directories(folder_); }

std::string RunCache::entry_path(const std::string& key) const {
  // Two-letter subfolders keep a folder of many thousand entries listable.
  return (std::filesystem::path(folder_) / key.substr(0, 2) / (key + ".run")).string();
}

std::optional<RunOutcome> RunCache::find(const std::string& key) const {
  std::ifstream in(entry_path(key), std::ios::binary);
  if (!in) return std::nullopt;
  const std::string bytes(std::istreambuf_iterator<char>(in), {});
  const std::size_t header = kMagic.size() + key.size() + 1 + 64 + 1;
  if (bytes.size() < header || bytes.compare(0, kMagic.size(), kMagic) != 0) return std::nullopt;
  if (bytes.compare(kMagic.size(), key.size(), key) != 0 || bytes[kMagic.size() + key.size()] != '\n') return std::nullopt;
  const std::string sum = bytes.substr(kMagic.size() + key.size() + 1, 64);
  const std::string payload = bytes.substr(header);
  if (bytes[header - 1] != '\n' || checksum(key, payload) != sum) return std::nullopt;
  try {
    RunOutcome o = decode_outcome(payload);
    o.from_cache = true;
    return o;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void RunCache::store(const std::string& key, const RunOutcome& outcome) const {
  if (outcome.status != RunStatus::Done && outcome.status != RunStatus::Unstable) return;
  const std::string path = entry_path(key);
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  const std::string payload = encode(outcome);
  write_file_atomic(path, std::string(kMagic) + key + "\n" + checksum(key, payload) + "\n" + payload);
}

}  // namespace sootfit::fit
