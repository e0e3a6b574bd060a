#pragma once
// SHA-256 (FIPS 180-4): names cache entries after their content and checks
// that an entry read back is the one written.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace sootfit {

class Sha256 {
 public:
  Sha256();
  Sha256& add(std::string_view bytes);
  // The digest of everything added; the object is spent afterwards.
  std::array<std::uint8_t, 32> digest();
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;  // bytes added
};

// The digest of `bytes` as 64 lower-case hexadecimal digits.
std::string sha256_hex(std::string_view bytes);

}  // namespace sootfit
