#pragma once
// Numbers in instrument files, and input quoted safely in messages.
#include <charconv>
#include <optional>
#include <string>
#include <string_view>

namespace sootfit::io::instrument {

// The whole cell as a double (a leading '+' allowed; with decimal_comma, ','
// is the decimal separator); nullopt if it is not one.
inline std::optional<double> number_cell(std::string_view cell, bool decimal_comma = false) {
  std::string text(cell);
  if (decimal_comma)
    for (char& c : text)
      if (c == ',') c = '.';
  const char* first = text.data();
  const char* last = first + text.size();
  if (text.size() > 1 && text[0] == '+' && text[1] != '-') ++first;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || end != last || first == last) return std::nullopt;
  return value;
}

// `cell` for a message: at most 40 characters, anything but printable ASCII
// shown as '?', so that a binary file is never echoed.
inline std::string quoted_cell(std::string_view cell) {
  std::string out = "`";
  for (std::size_t i = 0; i < cell.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(cell[i]);
    out += c >= 0x20 && c < 0x7F ? static_cast<char>(c) : '?';
  }
  if (cell.size() > 40) out += "...";
  return out + "`";
}

}  // namespace sootfit::io::instrument
