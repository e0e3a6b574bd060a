#pragma once
// The one Java .properties parser, shared by the JPK readers: `key=value`
// (or `key: value`), `#`/`!` comments, backslash escapes (`\:`, `\uXXXX`,
// line continuations). Lookups that fail are InputErrors naming the file and
// the member the properties came from, and the key.
#include <map>
#include <optional>
#include <string>

namespace sootfit::io::instrument {

class Properties {
 public:
  Properties() = default;
  // `file` and `member` are what errors name ("x.jpk-force", "segments/0/segment-header.properties").
  Properties(const std::string& text, std::string file, std::string member);

  bool has(const std::string& key) const { return values_.count(key) > 0; }
  std::optional<std::string> get(const std::string& key) const;
  std::string text(const std::string& key) const;  // required
  double number(const std::string& key) const;     // required, finite
  std::optional<double> optional_number(const std::string& key) const;
  // Keys from `other` that this one lacks are added (a segment's header over the shared data).
  void merge(const Properties& other);
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  std::map<std::string, std::string> values_;
  std::string file_, member_;
};

}  // namespace sootfit::io::instrument
