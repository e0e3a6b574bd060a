#include "properties.hpp"

#include <cmath>
#include <cstdlib>

#include "number_cell.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

void append_utf8(std::string& out, unsigned code) {
  if (code < 0x80) {
    out += static_cast<char>(code);
  } else if (code < 0x800) {
    out += static_cast<char>(0xC0 | (code >> 6));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (code >> 12));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Backslash escapes: \\uXXXX as UTF-8, \\t \\n \\r \\f, any other character as itself.
std::string unescape(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] != '\\' || i + 1 == raw.size()) {
      out += raw[i];
      continue;
    }
    const char c = raw[++i];
    if (c == 'u' && i + 4 < raw.size()) {
      unsigned code = 0;
      bool ok = true;
      for (std::size_t k = 1; k <= 4; ++k) {
        const int d = hex_digit(raw[i + k]);
        ok = ok && d >= 0;
        code = code * 16 + static_cast<unsigned>(d < 0 ? 0 : d);
      }
      if (ok) {
        append_utf8(out, code);
        i += 4;
        continue;
      }
    }
    out += c == 't' ? '\t' : c == 'n' ? '\n' : c == 'r' ? '\r' : c == 'f' ? '\f' : c;
  }
  return out;
}

bool continues(const std::string& line) {
  std::size_t n = 0;
  for (auto it = line.rbegin(); it != line.rend() && *it == '\\'; ++it) ++n;
  return n % 2 == 1;
}

}  // namespace

Properties::Properties(const std::string& text, std::string file, std::string member)
    : file_(std::move(file)), member_(std::move(member)) {
  std::string logical;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t\f");
    line = first == std::string::npos ? "" : line.substr(first);
    if (logical.empty() && (line.empty() || line[0] == '#' || line[0] == '!')) {
      if (end == text.size()) break;
      continue;
    }
    if (continues(line)) {
      line.pop_back();
      logical += line;
      if (end == text.size()) break;
      continue;
    }
    logical += line;
    // The key ends at the first unescaped '=' or ':' (or blank).
    std::size_t cut = 0;
    while (cut < logical.size() && logical[cut] != '=' && logical[cut] != ':' && logical[cut] != ' ' &&
           logical[cut] != '\t') {
      cut += logical[cut] == '\\' ? 2 : 1;
    }
    cut = std::min(cut, logical.size());
    std::size_t value = cut;
    while (value < logical.size() && (logical[value] == ' ' || logical[value] == '\t')) ++value;
    if (value < logical.size() && (logical[value] == '=' || logical[value] == ':')) ++value;
    while (value < logical.size() && (logical[value] == ' ' || logical[value] == '\t')) ++value;
    values_[unescape(logical.substr(0, cut))] = unescape(logical.substr(value));
    logical.clear();
    if (end == text.size()) break;
  }
}

std::optional<std::string> Properties::get(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

void Properties::fail(const std::string& key, const std::string& problem) const {
  throw InputError(file_, member_ + (key.empty() ? "" : ", key " + key), problem);
}

std::string Properties::text(const std::string& key) const {
  const auto value = get(key);
  if (!value) fail(key, "missing key");
  return *value;
}

std::optional<double> Properties::optional_number(const std::string& key) const {
  const auto value = get(key);
  if (!value) return std::nullopt;
  const auto number = number_cell(*value);
  if (!number || !std::isfinite(*number)) fail(key, "expected a finite number, found " + quoted_cell(*value));
  return number;
}

double Properties::number(const std::string& key) const {
  const auto value = optional_number(key);
  if (!value) fail(key, "missing key");
  return *value;
}

void Properties::merge(const Properties& other) {
  for (const auto& [key, value] : other.values_) values_.emplace(key, value);
}

}  // namespace sootfit::io::instrument
