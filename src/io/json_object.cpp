#include "sootfit/io/json_object.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sootfit/core/message_text.hpp"
#include "sootfit/io/json_text.hpp"

namespace sootfit::io {

using nlohmann::json;

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  std::ostringstream o;
  o << "a finite number";
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    o << " in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
  } else if (has_lo) {
    o << (lo_open ? " > " : " >= ") << lo;
  } else if (has_hi) {
    o << (hi_open ? " < " : " <= ") << hi;
  }
  return o.str();
}

namespace {

// Index just past the value that starts at `pos` when it is an object or
// array (matching brackets outside strings); npos if it is not one.
std::size_t end_of_container(const std::string& text, std::size_t pos) {
  if (pos >= text.size() || (text[pos] != '{' && text[pos] != '[')) return std::string::npos;
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = pos; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if ((c == '}' || c == ']') && --depth == 0) {
      return i + 1;
    }
  }
  return text.size();
}

// Position of `"key"` as a key of the object whose members start at `from`
// (just inside its opening brace): strings nested deeper are skipped.
std::size_t find_key(const std::string& text, const std::string& key, std::size_t from, std::size_t to) {
  int depth = 0;
  for (std::size_t i = from; i < to; ++i) {
    const char c = text[i];
    if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth < 0) return std::string::npos;
    } else if (c == '"') {
      std::size_t close = i + 1;
      while (close < to && text[close] != '"') close += text[close] == '\\' ? 2 : 1;
      if (depth == 0 && text.compare(i + 1, close - i - 1, key) == 0) {
        std::size_t after = close + 1;
        while (after < to && std::isspace(static_cast<unsigned char>(text[after]))) ++after;
        if (after < to && text[after] == ':') return i;
      }
      i = close;
    }
  }
  return std::string::npos;
}

}  // namespace

int JsonSource::line_of(const std::string& dotted_key) const {
  // Walk the dotted key object by object; a key that is missing gets the
  // line of its parent. Only the outermost object is searched at each level.
  std::size_t from = text.find('{'), to = text.size(), found = std::string::npos;
  if (from == std::string::npos) return 0;
  ++from;
  std::size_t start = 0;
  while (start <= dotted_key.size()) {
    const std::size_t dot = dotted_key.find('.', start);
    const std::string part = dotted_key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const std::size_t at = find_key(text, part, from, to);
    if (at == std::string::npos) break;
    found = at;
    if (dot == std::string::npos) break;
    std::size_t value = text.find(':', at) + 1;
    while (value < text.size() && std::isspace(static_cast<unsigned char>(text[value]))) ++value;
    const std::size_t end = end_of_container(text, value);
    if (end == std::string::npos) break;
    from = value + 1;
    to = end;
    start = dot + 1;
  }
  if (found == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(found), '\n'));
}

bool JsonSource::was_set_elsewhere(const std::string& dotted_key) const {
  for (const std::string& k : set_elsewhere)
    if (dotted_key == k || dotted_key.starts_with(k + ".")) return true;
  return false;
}

json parse_json_file(const std::string& path, std::shared_ptr<JsonSource>& source) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "", "is a directory; expected a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  source = std::make_shared<JsonSource>(JsonSource{path, buffer.str()});
  return parse_json_text(source->text, path);
}

JsonObject::JsonObject(const json& value, std::shared_ptr<const JsonSource> source, std::string path)
    : json_(value), source_(std::move(source)), path_(std::move(path)) {
  if (!json_.is_object()) {
    throw InputError(source_->file, path_.empty() ? "top level" : "key '" + path_ + "'",
                     "expected a JSON object { ... }, found " + std::string(json_.type_name()));
  }
}

std::string echoed(const json& v) { return truncate_for_message(v.dump()); }

std::string JsonObject::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

InputError JsonObject::error(const std::string& key, const std::string& problem) const {
  const std::string dotted = key_path(key);
  std::string where = "key '" + truncate_for_message(dotted) + "'";
  if (source_->was_set_elsewhere(dotted)) {
    where += " (" + source_->set_by + ")";
  } else if (const int line = source_->line_of(dotted); line > 0) {
    where += " (line " + std::to_string(line) + ")";
  }
  return InputError(source_->file, where, problem);
}

bool JsonObject::has(const std::string& key) const {
  known_.insert(key);
  return json_.contains(key);
}

const json& JsonObject::get(const std::string& key) const {
  known_.insert(key);
  if (!json_.contains(key)) throw error(key, "missing required key");
  read_.insert(key);
  return json_.at(key);
}

const json& JsonObject::value(const std::string& key) const { return get(key); }

double JsonObject::number(const std::string& key, Range range) const {
  const json& v = get(key);
  if (!v.is_number()) throw error(key, "expected " + range.describe() + ", found " + echoed(v));
  const double d = v.get<double>();
  if (!range.contains(d)) throw error(key, "expected " + range.describe() + ", found " + echoed(v));
  return d;
}

double JsonObject::number_or(const std::string& key, double fallback, Range range) const {
  return has(key) ? number(key, range) : fallback;
}

std::optional<double> JsonObject::optional_number(const std::string& key, Range range) const {
  if (!has(key)) return std::nullopt;
  return number(key, range);
}

std::int64_t JsonObject::integer(const std::string& key, std::int64_t lo, std::int64_t hi) const {
  const json& v = get(key);
  const std::string expected = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!v.is_number_integer()) throw error(key, "expected " + expected + ", found " + echoed(v));
  const auto i = v.get<std::int64_t>();
  if (i < lo || i > hi) throw error(key, "expected " + expected + ", found " + echoed(v));
  return i;
}

std::int64_t JsonObject::integer_or(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                    std::int64_t hi) const {
  return has(key) ? integer(key, lo, hi) : fallback;
}

std::string JsonObject::string(const std::string& key, const std::vector<std::string>& allowed) const {
  const json& v = get(key);
  std::string choices;
  for (const std::string& a : allowed) choices += (choices.empty() ? "" : ", ") + ("\"" + a + "\"");
  if (!v.is_string()) {
    throw error(key, "expected a string" + (choices.empty() ? "" : " (one of " + choices + ")") + ", found " + echoed(v));
  }
  const std::string s = v.get<std::string>();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    throw error(key, "expected one of " + choices + ", found \"" + truncate_for_message(s) + "\"");
  }
  return s;
}

std::string JsonObject::string_or(const std::string& key, const std::string& fallback,
                                  const std::vector<std::string>& allowed) const {
  return has(key) ? string(key, allowed) : fallback;
}

bool JsonObject::boolean_or(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const json& v = get(key);
  if (!v.is_boolean()) throw error(key, "expected true or false, found " + echoed(v));
  return v.get<bool>();
}

JsonObject JsonObject::object(const std::string& key) const {
  const json& v = get(key);
  if (!v.is_object()) throw error(key, "expected a JSON object { ... }, found " + std::string(v.type_name()));
  return JsonObject(v, source_, key_path(key));
}

std::optional<JsonObject> JsonObject::optional_object(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return object(key);
}

void JsonObject::finish() const {
  for (const auto& [key, v] : json_.items()) {
    if (read_.count(key)) continue;
    std::string known;
    for (const std::string& k : known_) known += (known.empty() ? "" : ", ") + k;
    throw error(key, "unknown key; expected one of: " + known);
  }
}

}  // namespace sootfit::io
