// best_scene.json: the fitted scene, written so that it runs from the report folder.
#include <filesystem>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::fit {

std::vector<std::string> write_best_scenes(const std::string& dir, const FitResult& result) {
  namespace fs = std::filesystem;
  bool all_equal = true;
  for (const nlohmann::json& scene : result.best_scenes) all_equal = all_equal && scene == result.best_scenes.front();
  const fs::path folder = fs::absolute(dir);
  std::vector<std::string> written;
  for (std::size_t k = 0; k < result.best_scenes.size(); ++k) {
    nlohmann::json scene = result.best_scenes[k];
    if (scene.contains("aggregate") && scene["aggregate"].contains("file") && scene["aggregate"]["file"].is_string()) {
      const fs::path file = scene["aggregate"]["file"].get<std::string>();
      if (file.is_absolute()) scene["aggregate"]["file"] = file.lexically_relative(folder).string();
    }
    const std::string name = all_equal ? "best_scene.json" : "best_scene_" + std::to_string(k) + ".json";
    const std::string path = (folder / name).string();
    write_file_atomic(path, scene.dump(2) + "\n");
    written.push_back(path);
    if (all_equal) break;
  }
  return written;
}

}  // namespace sootfit::fit
