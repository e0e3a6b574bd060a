#pragma once
// Pieces of input echoed in messages: a refused value, a header line, a key.
// Every echo goes through truncate_for_message, so that a 1 MB value gives a
// short message, not a 1 MB one.
#include <cstddef>
#include <string>
#include <string_view>

namespace sootfit {

// At most this many characters of an echoed value are shown.
inline constexpr std::size_t kMaxEchoedCharacters = 200;

// `text` itself when it has at most kMaxEchoedCharacters characters (bytes);
// otherwise its first kMaxEchoedCharacters followed by
// "... (N more characters)".
std::string truncate_for_message(std::string_view text);

}  // namespace sootfit
