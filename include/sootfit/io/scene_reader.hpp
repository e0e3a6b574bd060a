#pragma once
// Reads a scene file (JSON, documented in data/scenes/README.md) into an
// afm::Scene. Every bad input throws one InputError naming the file, the key
// (with its line) and what was expected.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/afm/scene.hpp"
#include "sootfit/io/json_object.hpp"

namespace sootfit::io {

// "dotted.key=value": replaces (or adds) one value of the scene before it is
// read; the value is JSON (a number, true, "text") or else a plain string.
struct SceneOverride {
  std::string key;
  nlohmann::json value;
  static SceneOverride parse(const std::string& assignment);
};

afm::Scene read_scene(const std::string& path, const std::vector<SceneOverride>& overrides = {});

// The same from an already parsed document (the fitter edits parameters in
// place); `path` names the file for messages and relative aggregate paths.
// Errors at the keys in `set_elsewhere` (or below them) say where the value
// came from (`set_by`) instead of giving a line of the file.
afm::Scene read_scene_json(const nlohmann::json& document, const std::string& path, const std::string& text,
                           const std::vector<std::string>& set_elsewhere = {},
                           const std::string& set_by = kGivenOnTheCommandLine);

// Sets a dotted key in a JSON document, creating objects along the way.
void set_dotted(nlohmann::json& document, const std::string& dotted_key, const nlohmann::json& value,
                const std::string& file);
// The value at a dotted key, or nullptr.
const nlohmann::json* find_dotted(const nlohmann::json& document, const std::string& dotted_key);

}  // namespace sootfit::io
