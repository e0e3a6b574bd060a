#pragma once
// Strict parsing of JSON text from a user's file (scenes, fit configurations,
// --set values). Beyond JSON's syntax it refuses, each with the line:
//   - nesting deeper than kMaxJsonDepth levels (deeper values would make the
//     recursive steps after parsing, such as printing a value, overflow the stack);
//   - a key given twice in one object (JSON leaves it open which one counts);
//   - a NUL byte anywhere (the parser would stop reading there, ignoring the rest);
//   - anything after the value but white space;
//   - a number beyond the range of a double (1e309).
#include <string>

#include <nlohmann/json.hpp>

#include "sootfit/core/errors.hpp"

namespace sootfit::io {

inline constexpr int kMaxJsonDepth = 256;

// A syntax error or a number out of range: not JSON at all. (The other
// refusals are plain InputErrors: the text is JSON, but not acceptable.)
class JsonSyntaxError : public InputError {
 public:
  using InputError::InputError;
};

// Parses `text`, read from `file` (named in every error).
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

}  // namespace sootfit::io
