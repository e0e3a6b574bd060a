#include "quick_fit.hpp"

#include <nlohmann/json.hpp>

#include "scratch.hpp"

namespace sootfit::test {

std::filesystem::path write_quick_fit(const std::filesystem::path& dir, const std::string& curve_file) {
  const std::string source = SOOTFIT_SOURCE_DIR;
  nlohmann::json config = nlohmann::json::parse(slurp(source + "/fits/demo/fit.json"));
  config["scene"] = source + "/data/scenes/single_particle_pull.json";
  config["curves"][0]["file"] = curve_file.empty() ? source + "/data/curves/demo_single_particle_pull.csv" : curve_file;
  config["optimizer"] = {{"pipeline", nlohmann::json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 3}}})},
                         {"covariance", false},
                         {"threads", 1}};
  const std::filesystem::path path = dir / "fit.json";
  write_text(path, config.dump(2) + "\n");
  return path;
}

}  // namespace sootfit::test
