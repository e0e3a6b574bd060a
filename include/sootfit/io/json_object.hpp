#pragma once
// Strict reading of a JSON object from a user's file: every key read is
// checked for type and range, unknown keys are errors, and every error names
// the file, the dotted key and (where it can be found) the line.
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/core/errors.hpp"

namespace sootfit::io {

// Allowed interval of a number.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range fraction() { return {0.0, 1.0, false, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

// The text of the file, for finding the line of a key, and the keys whose
// values came from elsewhere (the command line: --set, or a deposit option
// such as --aggregate), which have no line.
// Where keys set by overrides came from, by default (for messages).
inline const std::string kGivenOnTheCommandLine = "given on the command line";

struct JsonSource {
  std::string file;
  std::string text;
  std::vector<std::string> set_elsewhere = {};  // dotted keys; a key below one of them counts too
  std::string set_by = kGivenOnTheCommandLine;  // where those came from, for messages
  int line_of(const std::string& dotted_key) const;
  bool was_set_elsewhere(const std::string& dotted_key) const;
};

// Parses a whole JSON file strictly (parse_json_text in json_text.hpp: depth,
// duplicate keys, NUL bytes, trailing text); every error names the line.
nlohmann::json parse_json_file(const std::string& path, std::shared_ptr<JsonSource>& source);

// A value as written in a file, for a message: cut by truncate_for_message.
std::string echoed(const nlohmann::json& value);

class JsonObject {
 public:
  JsonObject(const nlohmann::json& value, std::shared_ptr<const JsonSource> source, std::string path);

  bool has(const std::string& key) const;
  double number(const std::string& key, Range range) const;
  double number_or(const std::string& key, double fallback, Range range) const;
  std::optional<double> optional_number(const std::string& key, Range range) const;
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi) const;
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi) const;
  std::string string(const std::string& key, const std::vector<std::string>& allowed = {}) const;
  std::string string_or(const std::string& key, const std::string& fallback,
                        const std::vector<std::string>& allowed = {}) const;
  bool boolean_or(const std::string& key, bool fallback) const;
  JsonObject object(const std::string& key) const;
  std::optional<JsonObject> optional_object(const std::string& key) const;
  // The raw value (marked as read); the caller checks its shape with error().
  const nlohmann::json& value(const std::string& key) const;

  // Throws for every key present but never read.
  void finish() const;
  // An InputError for this object's key.
  InputError error(const std::string& key, const std::string& problem) const;
  std::string key_path(const std::string& key) const;
  const std::string& file() const { return source_->file; }

 private:
  const nlohmann::json& get(const std::string& key) const;

  const nlohmann::json& json_;
  std::shared_ptr<const JsonSource> source_;
  std::string path_;
  mutable std::set<std::string> read_;
  mutable std::set<std::string> known_;  // every key asked for, present or not
};

}  // namespace sootfit::io
