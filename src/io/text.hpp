#pragma once
// Small text helpers shared by the file readers (src/io): case folding,
// trimming and quoting a piece of input for an error message.
#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

#include "sootfit/core/message_text.hpp"

namespace sootfit::io::text {

inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

inline std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\f\v");
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(" \t\f\v") - first + 1));
}

// `s`, for quoting input in a message, cut by truncate_for_message. Built by
// appends: `"`" + ... + "`"` trips a GCC 12 -Wrestrict false alarm.
inline std::string backticked(std::string_view s) {
  std::string text = "`";
  text += truncate_for_message(s);
  return text += '`';
}

}  // namespace sootfit::io::text
