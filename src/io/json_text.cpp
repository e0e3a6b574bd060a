#include "sootfit/io/json_text.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <set>
#include <vector>

#include "sootfit/core/message_text.hpp"

namespace sootfit::io {

using nlohmann::json;

namespace {

std::string line_at(const std::string& text, std::size_t offset) {
  const auto end = text.begin() + static_cast<std::ptrdiff_t>(std::min(offset, text.size()));
  return "line " + std::to_string(1 + std::count(text.begin(), end, '\n'));
}

// Walks the text outside strings: calls on_string(begin, end) for each string
// (offsets of its quotes) and on_other(offset) for every other character;
// either returns true to stop. Returns where it stopped (npos at the end).
template <class OnString, class OnOther>
std::size_t walk(const std::string& text, OnString on_string, OnOther on_other) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '"') {
      std::size_t close = i + 1;
      while (close < text.size() && text[close] != '"') close += text[close] == '\\' ? 2 : 1;
      if (on_string(i, close)) return i;
      i = close;
    } else if (on_other(i)) {
      return i;
    }
  }
  return std::string::npos;
}

// Where nesting first goes deeper than kMaxJsonDepth (npos if it never does).
std::size_t too_deep_at(const std::string& text) {
  int depth = 0;
  return walk(
      text, [](std::size_t, std::size_t) { return false; },
      [&](std::size_t i) {
        if (text[i] == '{' || text[i] == '[') return ++depth > kMaxJsonDepth;
        if (text[i] == '}' || text[i] == ']') --depth;
        return false;
      });
}

// Where the index-th key (0-based, in the order of the text) starts.
std::size_t key_at(const std::string& text, long index) {
  long seen = -1;
  return walk(
      text,
      [&](std::size_t, std::size_t close) {
        std::size_t after = close + 1;
        while (after < text.size() && std::isspace(static_cast<unsigned char>(text[after]))) ++after;
        return after < text.size() && text[after] == ':' && ++seen == index;
      },
      [](std::size_t) { return false; });
}

// Where the first number beyond the range of a double starts.
std::size_t overflowing_number_at(const std::string& text) {
  bool in_number = false;
  return walk(
      text, [&](std::size_t, std::size_t) { return in_number = false; },
      [&](std::size_t i) {
        const char c = text[i];
        const bool number_char = std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' ||
                                 c == 'e' || c == 'E';
        if (!number_char || in_number) {
          in_number = number_char && in_number;
          return false;
        }
        in_number = true;
        return std::isinf(std::strtod(text.c_str() + i, nullptr));
      });
}

struct DuplicateKey {
  std::string key;
  long index;  // of the key in the text
};

}  // namespace

json parse_json_text(const std::string& text, const std::string& file) {
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    throw InputError(file, line_at(text, nul),
                     "a NUL byte (binary data?) in the text; expected JSON text only, up to the end of the file");
  }
  if (const std::size_t deep = too_deep_at(text); deep != std::string::npos) {
    throw InputError(file, line_at(text, deep),
                     "nested more than " + std::to_string(kMaxJsonDepth) +
                         " levels deep; expected at most " + std::to_string(kMaxJsonDepth) + " levels of [ ] and { }");
  }
  std::vector<std::set<std::string>> open_objects;
  long keys = 0;
  const json::parser_callback_t check_keys = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      open_objects.pop_back();
    } else if (event == json::parse_event_t::key) {
      const std::string& key = parsed.get_ref<const std::string&>();
      if (!open_objects.back().insert(key).second) throw DuplicateKey{key, keys};
      ++keys;
    }
    return true;
  };
  try {
    return json::parse(text, check_keys, true, /*ignore_comments=*/false);
  } catch (const DuplicateKey& d) {
    throw InputError(file, line_at(text, key_at(text, d.index)),
                     "the key \"" + truncate_for_message(d.key) +
                         "\" appears twice in one object; expected each key once (which one should count?)");
  } catch (const json::parse_error& e) {
    throw JsonSyntaxError(file, line_at(text, e.byte),
                          "not valid JSON: " + truncate_for_message(e.what()));
  } catch (const json::out_of_range& e) {  // a number beyond the range of a double
    throw JsonSyntaxError(file, line_at(text, overflowing_number_at(text)),
                          "not valid JSON: " + truncate_for_message(e.what()) +
                              "; expected numbers within the range of a double (about 1.8e308)");
  }
}

}  // namespace sootfit::io
