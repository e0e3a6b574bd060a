// best_scene.json: the fitted scene, written so that it runs from the report folder.
#include <algorithm>
#include <filesystem>

#include "sootfit/fit/report.hpp"

namespace sootfit::fit {

namespace fs = std::filesystem;

std::vector<std::string> best_scene_files_in(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("best_scene", 0) == 0 && e.path().extension() == ".json") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> stage_best_scenes(const std::string& dir, const FitResult& result, PendingFiles& set) {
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
    set.add(write_temporary(path, [&](std::ostream& out) { out << scene.dump(2) << "\n"; }), path);
    written.push_back(path);
    if (all_equal) break;
  }
  // Best scenes of an earlier report that this one does not write would show another fit.
  for (const std::string& old : best_scene_files_in(dir)) {
    const std::string path = (folder / fs::path(old).filename()).string();
    if (std::find(written.begin(), written.end(), path) == written.end()) set.add("", path);
  }
  return written;
}

std::vector<std::string> write_best_scenes(const std::string& dir, const FitResult& result) {
  PendingFiles set;
  std::vector<std::string> written = stage_best_scenes(dir, result, set);
  set.commit();
  return written;
}

}  // namespace sootfit::fit
