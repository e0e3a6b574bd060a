#pragma once
// Help for a fit parameter name that leads to no number in the scene: the
// names it was probably meant to be, a key that exists only in another mode,
// or the fitted offset that has its own key.
#include <string>

#include <nlohmann/json.hpp>

namespace sootfit::fit {

// One sentence (empty when there is nothing to suggest) to append to the
// "unknown parameter" error for `name` in `scene`.
std::string unknown_parameter_hint(const nlohmann::json& scene, const std::string& name);

}  // namespace sootfit::fit
