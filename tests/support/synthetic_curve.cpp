#include "synthetic_curve.hpp"

#include <fstream>
#include <iomanip>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::test {

std::size_t write_synthetic_curve(const SyntheticCurve& c, const std::filesystem::path& path) {
  std::vector<io::SceneOverride> overrides;
  for (const auto& [key, value] : c.values) overrides.push_back({key, nlohmann::json(value)});
  const afm::Scene scene = io::read_scene(c.scene, overrides);
  afm::Experiment experiment(scene);
  const afm::ExperimentResult run = experiment.run();
  Random rng(c.seed);
  std::ofstream out(path);
  out << "# synthetic curve of " << c.scene << ", noise " << c.noise_N << " N, seed " << c.seed << "\n";
  out << "time_s,displacement_m,force_N\n" << std::setprecision(17);
  const double z0 = run.curve.front().base_z_m;
  for (const afm::CurveSample& s : run.curve) {
    out << s.time_s << ',' << s.base_z_m - z0 << ',' << s.force_apparent_N + c.noise_N * rng.normal() << '\n';
  }
  return run.curve.size();
}

}  // namespace sootfit::test
