#include "sootfit/core/message_text.hpp"

namespace sootfit {

std::string truncate_for_message(std::string_view text) {
  if (text.size() <= kMaxEchoedCharacters) return std::string(text);
  std::string out(text.substr(0, kMaxEchoedCharacters));
  out += "... (" + std::to_string(text.size() - kMaxEchoedCharacters) + " more characters)";
  return out;
}

}  // namespace sootfit
